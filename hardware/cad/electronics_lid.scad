// Lid of the electronics enclosure: power switch (6 mm panel hole), status LED (3 mm) and four M2
// clearance holes into the enclosure's corner inserts. Print flat.
include <common.scad>
use <electronics_enclosure.scad>
$fn = 32;

module electronics_lid() {
    o = enclosure_outer();
    lid = 2;
    difference() {
        union() {
            cube([o[0], o[1], lid]);
            // locating lip inside the walls
            translate([wall_mm + clearance_mm + 7, wall_mm + clearance_mm, lid])
                difference() {
                    cube([o[0] - 2 * (wall_mm + clearance_mm + 7), o[1] - 2 * (wall_mm + clearance_mm), 2]);
                    translate([1.2, 1.2, -1]) cube([o[0] - 2 * (wall_mm + clearance_mm + 7) - 2.4,
                                                    o[1] - 2 * (wall_mm + clearance_mm) - 2.4, 4]);
                }
        }
        for (x = [wall_mm + 3.5, o[0] - wall_mm - 3.5], y = [wall_mm + 3.5, o[1] - wall_mm - 3.5])
            translate([x, y, -1]) cylinder(d = m2_hole_mm, h = lid + 4);
        translate([o[0] * 0.3, o[1] / 2, -1]) cylinder(d = 6.2, h = lid + 4);   // power switch
        translate([o[0] * 0.7, o[1] / 2, -1]) cylinder(d = 3.1, h = lid + 4);   // status LED
    }
}

electronics_lid();
