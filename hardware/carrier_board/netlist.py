#!/usr/bin/env python3
"""Carrier-board netlist: load hardware/carrier_board/netlist.yaml and check it against the pin map.

Checks (each failure names the file and the net, pin or signal at fault):
  * every net joins two or more pins (no single-ended net) and names only pins that exist;
  * no pin is in two nets, and every pin of every part is either in a net or listed in no_connect;
  * every signal of hardware/pin_map.json is a net of the same name that includes the Nano (U1)
    on that signal's header pin.

    python hardware/carrier_board/netlist.py            # check, then print a one-line summary per net
    python hardware/carrier_board/netlist.py --quiet    # check only (exit status 0 or 2)
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
DEFAULT_NETLIST = HERE / "netlist.yaml"
DEFAULT_PIN_MAP = HERE.parent / "pin_map.json"
MCU_REF = "U1"
SUPPORTED_VERSIONS = {1}


class NetlistError(ValueError):
    """The netlist is malformed or disagrees with the pin map; the message names file and item."""


@dataclass(frozen=True)
class Netlist:
    """A parsed netlist. `parts` maps reference (U1, J3, ...) to (description, pin names)."""

    path: Path
    board: str
    parts: dict[str, tuple[str, tuple[str, ...]]]
    nets: dict[str, tuple[str, ...]]  # net name -> "REF.PIN" nodes
    no_connect: tuple[str, ...]

    def net_of(self, node: str) -> str | None:
        """The net a "REF.PIN" node is in, or None."""
        for name, nodes in self.nets.items():
            if node in nodes:
                return name
        return None


def _split(node: str) -> tuple[str, str]:
    ref, _, pin = str(node).partition(".")
    return ref, pin


def load_netlist(path: Path = DEFAULT_NETLIST) -> Netlist:
    """Read the netlist YAML and check its internal consistency (see module docstring)."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise NetlistError(f"{path}: cannot read netlist: {exc}") from exc
    if not isinstance(raw, dict) or raw.get("version") not in SUPPORTED_VERSIONS:
        got = raw.get("version") if isinstance(raw, dict) else None
        raise NetlistError(f"{path}: field 'version' is {got!r}; this reader knows {sorted(SUPPORTED_VERSIONS)}")
    parts: dict[str, tuple[str, tuple[str, ...]]] = {}
    for section in ("parts", "connectors"):
        for ref, body in (raw.get(section) or {}).items():
            if ref in parts:
                raise NetlistError(f"{path}: {section}.{ref}: reference used twice")
            if not isinstance(body, dict) or "pins" not in body or "part" not in body:
                raise NetlistError(f"{path}: {section}.{ref}: needs fields 'part' and 'pins'")
            pins = tuple(str(p) for p in body["pins"])
            if len(set(pins)) != len(pins):
                raise NetlistError(f"{path}: {section}.{ref}: a pin name repeats")
            parts[ref] = (str(body["part"]), pins)
    nets = {str(k): tuple(str(n) for n in v) for k, v in (raw.get("nets") or {}).items()}
    no_connect = tuple(str(n) for n in raw.get("no_connect") or ())
    netlist = Netlist(path=path, board=str(raw.get("board", "")), parts=parts, nets=nets,
                      no_connect=no_connect)
    _check_structure(netlist)
    return netlist


def _check_structure(nl: Netlist) -> None:
    used: dict[str, str] = {}
    for net, nodes in nl.nets.items():
        if len(set(nodes)) < 2:
            raise NetlistError(f"{nl.path}: net '{net}' is single-ended ({list(nodes)}); a net needs two ends")
        for node in nodes:
            ref, pin = _split(node)
            if ref not in nl.parts or pin not in nl.parts[ref][1]:
                raise NetlistError(f"{nl.path}: net '{net}': no such pin '{node}'")
            if node in used:
                raise NetlistError(f"{nl.path}: pin '{node}' is in nets '{used[node]}' and '{net}'")
            used[node] = net
    for node in nl.no_connect:
        ref, pin = _split(node)
        if ref not in nl.parts or pin not in nl.parts[ref][1]:
            raise NetlistError(f"{nl.path}: no_connect: no such pin '{node}'")
        if node in used:
            raise NetlistError(f"{nl.path}: pin '{node}' is both no_connect and in net '{used[node]}'")
    for ref, (_, pins) in nl.parts.items():
        for pin in pins:
            node = f"{ref}.{pin}"
            if node not in used and node not in nl.no_connect:
                raise NetlistError(f"{nl.path}: pin '{node}' is in no net; connect it or list it in no_connect")


def check_against_pin_map(nl: Netlist, pin_map_path: Path = DEFAULT_PIN_MAP) -> None:
    """Every pin-map signal must be a net of that name containing U1.<its header pin>."""
    pin_map = json.loads(Path(pin_map_path).read_text())
    for entry in pin_map["pins"]:
        signal, pin = entry["signal"], entry["pin"]
        if signal not in nl.nets:
            raise NetlistError(f"{nl.path}: pin-map signal '{signal}' ({pin_map_path}) is not a net")
        if f"{MCU_REF}.{pin}" not in nl.nets[signal]:
            raise NetlistError(f"{nl.path}: net '{signal}' does not reach {MCU_REF}.{pin}, "
                               f"where {pin_map_path} puts it")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--netlist", type=Path, default=DEFAULT_NETLIST, help="netlist YAML (default: beside this script)")
    ap.add_argument("--pin-map", type=Path, default=DEFAULT_PIN_MAP, help="pin map JSON (default: hardware/pin_map.json)")
    ap.add_argument("--quiet", action="store_true", help="print nothing when the checks pass")
    args = ap.parse_args(argv)
    try:
        nl = load_netlist(args.netlist)
        check_against_pin_map(nl, args.pin_map)
    except NetlistError as exc:
        print(f"netlist.py: {exc}", file=sys.stderr)
        return 2
    if not args.quiet:
        for net, nodes in nl.nets.items():
            print(f"{net:<14} {' '.join(nodes)}")
        print(f"ok: {len(nl.nets)} nets, {len(nl.parts)} parts and connectors, {len(nl.no_connect)} pins left open")
    return 0


if __name__ == "__main__":
    sys.exit(main())
