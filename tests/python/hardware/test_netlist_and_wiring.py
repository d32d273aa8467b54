"""Carrier-board netlist (checked against the pin map) and the wiring diagram rendered from it."""
from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

HARDWARE = Path(__file__).resolve().parents[3] / "hardware"
NETLIST = HARDWARE / "carrier_board" / "netlist.yaml"


@pytest.fixture(scope="module")
def netlist_mod(load_script):
    return load_script("carrier_board/netlist.py")


def test_every_pin_map_signal_is_a_net_on_its_nano_pin(netlist_mod, pin_map):
    nl = netlist_mod.load_netlist(NETLIST)
    netlist_mod.check_against_pin_map(nl, HARDWARE / "pin_map.json")
    for entry in pin_map["pins"]:
        assert f"U1.{entry['pin']}" in nl.nets[entry["signal"]]


def test_no_net_is_single_ended_and_no_pin_is_forgotten(netlist_mod):
    nl = netlist_mod.load_netlist(NETLIST)
    assert all(len(set(nodes)) >= 2 for nodes in nl.nets.values())
    every_pin = {f"{ref}.{p}" for ref, (_, pins) in nl.parts.items() for p in pins}
    wired = {n for nodes in nl.nets.values() for n in nodes}
    assert wired | set(nl.no_connect) == every_pin


def test_power_reaches_every_board(netlist_mod):
    nl = netlist_mod.load_netlist(NETLIST)
    assert {"U1.VIN", "U2.VM"} <= set(nl.nets["VBAT"]), "battery (after the switch) feeds the Nano and the motors"
    assert {"U2.VCC", "U3.VIN"} <= set(nl.nets["3V3"]), "3.3 V logic from the Nano"
    assert "U1.A7" in nl.nets["VBAT_SENSE"] and "R1.2" in nl.nets["VBAT_SENSE"], "the low-battery divider reaches A7"
    assert {"U1.GND", "U2.GND", "U3.GND", "J1.-"} <= set(nl.nets["GND"])
    assert "U3.ADDR" in nl.nets["GND"], "ADDR to GND puts the MPR121 at 0x5A (robot_3bar.json)"
    assert nl.net_of("J2.+") == "VBAT_RAW", "the charge port must bypass the switch"


def _mutated(tmp_path, mutate):
    raw = yaml.safe_load(NETLIST.read_text())
    mutate(raw)
    path = tmp_path / "netlist.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def test_broken_netlists_are_rejected_with_the_culprit_named(netlist_mod, tmp_path):
    def single_ended(raw):
        raw["nets"]["I2C_SDA"] = ["U1.A4"]
        raw["no_connect"].append("U3.SDA")

    def double_use(raw):
        raw["nets"]["I2C_SCL"] = ["U1.A5", "U3.SCL", "U3.SDA"]

    def forgotten(raw):
        del raw["nets"]["LED_ANODE"]

    def typo(raw):
        raw["nets"]["MPR121_IRQ"] = ["U1.D2", "U3.IRQQ"]

    for mutate, needle in [(single_ended, "single-ended"), (double_use, "U3.SDA"),
                           (forgotten, "R3.2"), (typo, "U3.IRQQ")]:
        with pytest.raises(netlist_mod.NetlistError, match=needle):
            netlist_mod.load_netlist(_mutated(tmp_path, mutate))


def test_a_signal_moved_away_from_its_pin_map_pin_is_caught(netlist_mod, tmp_path):
    def move(raw):
        raw["nets"]["TB6612_PWMA"] = ["U1.D11", "U2.PWMA"]
        raw["no_connect"] = [n for n in raw["no_connect"] if n != "U1.D11"] + ["U1.D5"]

    nl = netlist_mod.load_netlist(_mutated(tmp_path, move))
    with pytest.raises(netlist_mod.NetlistError, match="TB6612_PWMA.*U1.D5"):
        netlist_mod.check_against_pin_map(nl, HARDWARE / "pin_map.json")


def test_cli_checks_and_summarises():
    r = subprocess.run([sys.executable, str(HARDWARE / "carrier_board" / "netlist.py")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1].startswith("ok:")


def test_wiring_diagram_renders_and_shows_every_signal(tmp_path, pin_map):
    r = subprocess.run([sys.executable, str(HARDWARE / "wiring" / "render_wiring.py"), "--out", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    png = (tmp_path / "wiring.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    svg = ET.parse(tmp_path / "wiring.svg").getroot()
    texts = {t.text for t in svg.iter("{http://www.w3.org/2000/svg}text")}
    for entry in pin_map["pins"]:
        assert entry["signal"] in texts or any(entry["signal"] in (t or "") for t in texts), entry["signal"]
    # the committed copy is what the generator makes today
    committed = (HARDWARE / "wiring" / "wiring.dot").read_text()
    assert committed == (tmp_path / "wiring.dot").read_text(), "re-run hardware/wiring/render_wiring.py"
