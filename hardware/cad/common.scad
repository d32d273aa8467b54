// Shared placement rules of the printed parts (millimetres). The motor sits beside the rod inside
// the motor enclosure; its shaft points at the end cap and carries the winch.
include <params.scad>

winch_flange_radius_mm = 6.0;
winch_core_length_mm = 6.0;
winch_flange_mm = 1.2;

// motor axis offset from the rod axis, along +y
function motor_axis_offset() = rod_radius_mm + wall_mm + gearbox_height_mm / 2 + clearance_mm;
// the line leaves the winch core tangentially and runs parallel to the rod to the end cap
function winch_line_exit_xy() = [winch_radius_mm, motor_axis_offset(), 0];

module d_shaft(extra = 0, length = 10) {
    intersection() {
        cylinder(d = shaft_diameter_mm + 2 * extra, h = length);
        translate([-(shaft_diameter_mm / 2 + extra), -(shaft_diameter_mm / 2 + extra), 0])
            cube([shaft_diameter_mm + 2 * extra, shaft_flat_mm + 2 * extra, length]);
    }
}
