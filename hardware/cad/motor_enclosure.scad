// Motor enclosure with winch cavity: a cylinder of the robot file's motor-assembly radius and
// length, clamped on the rod at motor_assembly_offset_from_centre_m. The gearmotor (with its
// encoder) slides into the pocket from the strut-centre face (z = 0); its shaft reaches into the
// winch cavity at the cap-side face, and the line leaves through the exit hole toward the end cap.
// One M2 screw into a heat-set insert clamps the rod. Print standing on the z = 0 face.
include <common.scad>
$fn = 40;

module motor_enclosure() {
    L = motor_assembly_length_mm;
    R = motor_assembly_radius_mm;
    d = motor_axis_offset();
    pocket_len = gearmotor_length_mm + clearance_mm;
    cavity_r = winch_flange_radius_mm + 0.5;
    difference() {
        cylinder(r = R, h = L);
        // rod bore, through
        translate([0, 0, -1]) cylinder(r = rod_radius_mm + clearance_mm, h = L + 2);
        // gearmotor pocket, open at z = 0
        translate([-(gearbox_width_mm / 2 + clearance_mm), d - gearbox_height_mm / 2 - clearance_mm, -1])
            cube([gearbox_width_mm + 2 * clearance_mm, gearbox_height_mm + 2 * clearance_mm, pocket_len + 1]);
        // shaft passage and winch cavity
        translate([0, d, pocket_len - 0.5]) cylinder(d = shaft_diameter_mm + 2, h = 3);
        translate([0, d, pocket_len + wall_mm]) cylinder(r = cavity_r, h = L - pocket_len - 2 * wall_mm);
        // side window to fit the winch and tie the line
        translate([0, d + cavity_r / 2, pocket_len + wall_mm + (L - pocket_len - 2 * wall_mm) / 2])
            cube([2 * cavity_r, cavity_r + 2 * R, L - pocket_len - 2 * wall_mm], center = true);
        // line exit toward the end cap
        translate(winch_line_exit_xy() + [0, 0, L - wall_mm - 1]) cylinder(d = line_hole_mm + 0.4, h = wall_mm + 2);
        // rod clamp: M2 insert from the side opposite the motor
        translate([0, -R - 1, L / 2]) rotate([-90, 0, 0]) cylinder(d = m2_insert_mm, h = R - rod_radius_mm + 1);
        // motor and encoder leads out of the centre-side face
        translate([0, -(rod_radius_mm + wall_mm + 3), -1]) cylinder(d = 3, h = pocket_len);
    }
}

motor_enclosure();
