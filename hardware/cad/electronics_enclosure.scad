// Electronics enclosure: an open box of the robot file's electronics-housing length, centred on
// the strut, holding the carrier board (Nano 33 IoT, TB6612, MPR121) over the 2S pack. The rod
// runs through a channel in the floor. The end wall has the Nano's USB opening (flashing and
// provisioning) and the XT30 charge port; the lid (electronics_lid.scad) carries the switch and LED.
// Print open side up; four M2 heat-set inserts in the corner posts hold the lid.
include <common.scad>
$fn = 32;

function enclosure_outer() = [electronics_housing_length_mm,
                              board_width_mm + 2 * clearance_mm + 2 * wall_mm,
                              wall_mm + 2 * rod_radius_mm + 2 + battery_height_mm + 20];
post_mm = 7;

module electronics_enclosure() {
    o = enclosure_outer();
    floor_top = wall_mm + 2 * rod_radius_mm + 2;
    difference() {
        union() {
            difference() {
                cube(o);
                translate([wall_mm, wall_mm, wall_mm]) cube([o[0] - 2 * wall_mm, o[1] - 2 * wall_mm, o[2]]);
            }
            // thick floor carrying the rod channel
            cube([o[0], o[1], floor_top]);
            // corner posts for the lid screws
            for (x = [wall_mm, o[0] - wall_mm - post_mm], y = [wall_mm, o[1] - wall_mm - post_mm])
                translate([x, y, 0]) cube([post_mm, post_mm, o[2]]);
        }
        // rod channel along the length
        translate([-1, o[1] / 2, wall_mm + rod_radius_mm + 1]) rotate([0, 90, 0])
            cylinder(r = rod_radius_mm + clearance_mm, h = o[0] + 2);
        // lid screw inserts
        for (x = [wall_mm, o[0] - wall_mm - post_mm], y = [wall_mm, o[1] - wall_mm - post_mm])
            translate([x + post_mm / 2, y + post_mm / 2, o[2] - 6]) cylinder(d = m2_insert_mm, h = 7);
        // Nano micro-USB opening and XT30 charge port in the +x end wall
        translate([o[0] - wall_mm - 1, o[1] / 2 - 6, o[2] - 12]) cube([wall_mm + 2, 12, 8]);
        translate([o[0] - wall_mm - 1, 6 + post_mm, floor_top + 2]) cube([wall_mm + 2, 10.5, 5.5]);
        // balance-lead slot in the -x end wall
        translate([-1, o[1] / 2 - 5, floor_top + 2]) cube([wall_mm + 2, 10, 4]);
        // motor and sensor leads, both end walls
        for (x = [-1, o[0] - wall_mm - 1]) translate([x, o[1] - wall_mm - post_mm - 8, o[2] - 8]) cube([wall_mm + 2, 6, 9]);
    }
}

electronics_enclosure();
