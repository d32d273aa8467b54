# Power budget inputs for one strut (one 2S pack feeds one Nano 33 IoT, one TB6612 and two motors).
# Read by hardware/power/power_budget.py together with base_station/tensegrity_base/data/reference/robot_3bar.json (gear
# ratio, no-load output speed, winch radius). Every number says where it comes from; "assumed"
# numbers are engineering guesses to be replaced by bench measurements (see README.md here).
version: 1
battery:
  cells: 2
  nominal_v: 7.4        # LiPo 3.7 V/cell nominal
  full_v: 8.4           # 4.2 V/cell
  cutoff_v: 6.6         # 3.3 V/cell: stop here to protect the pack
  capacity_ah: 0.45     # the BOM's 2S 450 mAh pack
  usable_fraction: 0.8  # assumed: capacity delivered above cut-off at ~1C
  max_c_rate: 20        # pack label
driver:
  name: TB6612FNG (Toshiba datasheet, SparkFun ROB-14451)
  continuous_a_per_channel: 1.2
  peak_a_per_channel: 3.2
  vm_max_v: 13.5        # recommended operating maximum (15 V absolute)
  on_resistance_ohm: 0.5  # datasheet typical, high + low side per channel
motor:
  name: Pololu-style 150:1 micro metal gearmotor, HP 6 V
  rated_v: 6.0             # Pololu micro metal gearmotor datasheet, HP 6V motor
  stall_a_at_rated_v: 1.6  # same source (extrapolated stall current of the HP 6V motor)
  no_load_a_at_rated_v: 0.10  # same source, approximate
  gearbox_efficiency: 0.6  # assumed: Pololu publishes no efficiency for the gearbox alone
controller:
  max_duty: 0.7            # robot_3bar.json tendon_controller_as_published.output: 70 % of full PWM
  run_fraction: 0.5        # assumed: share of a navigation run that each motor is driven
  typical_tendon_tension_n: 10.0  # assumed running line tension while winding; measure with a spring scale
electronics:                # steady currents at the 3.3 V rail (the Nano's buck converter makes 3.3 V from VIN)
  regulator_efficiency: 0.85  # assumed for the Nano 33 IoT's MPM3610 buck converter at ~100 mA
  loads_a_at_3v3:
    nano33iot_wifi_connected: 0.110  # estimate: SAMD21 at 48 MHz (~7 mA) + NINA-W102 WiFi station (~100 mA average)
    mpr121: 0.001                    # MPR121 datasheet: well under 1 mA in run mode
    tb6612_logic: 0.002              # TB6612FNG datasheet: VCC supply current, max
    status_led: 0.004                # (3.3 V - 2.0 V) / 330 ohm
