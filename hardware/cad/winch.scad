// Winch spool: core radius = motors.winch_radius_m of the robot file (3.5 mm), flanges to keep the
// wound line on the core, a D bore for the gearmotor's 3 mm output shaft and a cross hole to tie
// the line. Print flange-down; 100 % infill so the D bore does not strip.
include <common.scad>
$fn = 40;

module winch() {
    total = winch_core_length_mm + 2 * winch_flange_mm;
    difference() {
        union() {
            cylinder(r = winch_flange_radius_mm, h = winch_flange_mm);
            cylinder(r = winch_radius_mm, h = total);
            translate([0, 0, total - winch_flange_mm]) cylinder(r = winch_flange_radius_mm, h = winch_flange_mm);
        }
        translate([0, 0, -1]) d_shaft(extra = clearance_mm / 2, length = total + 2);
        // tie hole across the core, clear of the shaft
        translate([0, 0, total / 2]) rotate([0, 90, 0])
            translate([0, winch_radius_mm - 0.9, 0]) cylinder(d = line_hole_mm, h = 4 * winch_radius_mm, center = true);
    }
}

winch();
