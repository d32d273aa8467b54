// End cap: a sphere of the robot file's end-cap radius on the end of the rod, with three line
// eyelets (each cap anchors three tendons in robot_3bar.json: tendons.pairs) and a guide hole
// parallel to the rod through which the actuated tendon leaves the motor enclosure's winch.
// Print with the rod bore vertical, 30 % infill, no supports. Paint or tape it in the rod colour.
include <common.scad>
$fn = 40;

eyelet_depth_mm = 3.5;   // line tunnel depth below the sphere surface
eyelet_polar_deg = 55;   // tunnels sit on a ring this far from the outer pole

module end_cap() {
    r = end_cap_radius_mm;
    difference() {
        sphere(r = r);
        // rod bore from the inner side (-z) up to the sphere centre; glue or press fit
        translate([0, 0, -r - 1]) cylinder(r = rod_radius_mm + clearance_mm / 2, h = r + 1);
        // three eyelet tunnels, 120 degrees apart around the rod axis
        for (a = [0, 120, 240]) rotate([0, 0, a]) rotate([0, eyelet_polar_deg, 0])
            translate([0, 0, r - eyelet_depth_mm]) rotate([90, 0, 0])
                cylinder(d = line_hole_mm, h = 2 * r, center = true);
        // guide hole for the actuated tendon, on the winch's line-exit axis
        translate(winch_line_exit_xy()) cylinder(d = line_hole_mm + 0.4, h = 4 * r, center = true);
    }
}

end_cap();
