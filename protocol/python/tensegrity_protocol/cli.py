"""`tensegrity-proto`: encode and decode frames between FRAME_JSON and hex, and manage robot keys.

The encode/decode behaviour is a contract shared with the C tool `tg-proto` (SPEC section 12):
errors print `error: <CODE_NAME>: <plain words>` on stderr and exit 1; usage errors exit 2.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from tensegrity_protocol.codec import decode, encode, frame_size
from tensegrity_protocol.errors import ProtocolError
from tensegrity_protocol.frame import Frame
from tensegrity_protocol.keys import KeyFileError, fingerprint, parse_key_hex, read_key_file, write_new_key
from tensegrity_protocol.table import default_table


class UsageError(Exception):
    """Bad options or unreadable inputs: exit status 2."""


def _add_key_options(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--key-hex", metavar="HEX", help="the 32-byte robot key as 64 hex characters")
    g.add_argument("--key-file", metavar="PATH",
                   help="file holding the key: 64 hex characters (whitespace ignored) or 32 raw bytes")


def _key(args: argparse.Namespace) -> bytes:
    try:
        if args.key_hex is not None:
            return parse_key_hex(args.key_hex, "--key-hex")
        if args.key_file is not None:
            return read_key_file(args.key_file)
        env = os.environ.get("TG_KEY_HEX")
        if env:
            return parse_key_hex(env, "environment variable TG_KEY_HEX")
    except KeyFileError as exc:
        raise UsageError(str(exc)) from None
    raise UsageError("no key: give --key-hex HEX or --key-file PATH, or set TG_KEY_HEX")


def _read_input(source: str | None) -> str:
    if source is None or source == "-":
        return sys.stdin.read()
    try:
        with open(source, encoding="utf-8") as fh:
            return fh.read()
    except OSError as exc:
        raise UsageError(f"{source}: cannot read ({exc.strerror})") from None


def _cmd_encode(args: argparse.Namespace) -> int:
    key = _key(args)
    where = "stdin" if args.input in (None, "-") else args.input
    text = _read_input(args.input)
    try:
        obj: Any = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProtocolError("BAD_FIELD", f"{where}: not JSON (line {exc.lineno} column {exc.colno}: {exc.msg})") \
            from None
    print(encode(Frame.from_json(obj), key).hex())
    return 0


def _cmd_decode(args: argparse.Namespace) -> int:
    key = _key(args)
    table_hash = None
    if args.table_hash is not None:
        try:
            table_hash = int(args.table_hash, 0)
        except ValueError:
            raise UsageError(f"--table-hash: {args.table_hash!r} is not an integer") from None
        if not 0 <= table_hash <= 0xFFFFFFFF:
            raise UsageError(f"--table-hash: {table_hash} is outside 0..4294967295")
    if args.hex is not None and args.hex != "-":
        text = args.hex
    else:
        text = sys.stdin.read()
    clean = "".join(text.split())
    try:
        data = bytes.fromhex(clean)
    except ValueError:
        raise ProtocolError("BAD_FIELD", "input: not an even number of hex digits") from None
    frame = decode(data, key, table_hash=table_hash)
    print(json.dumps(frame.to_json()))
    return 0


def _cmd_keygen(args: argparse.Namespace) -> int:
    try:
        key = write_new_key(args.out, force=args.force)
    except KeyFileError as exc:
        raise UsageError(str(exc)) from None
    print(f"wrote a new robot key to {args.out} (mode 0600), fingerprint {fingerprint(key)}")
    print("provision it to each strut over USB serial (see protocol/SPEC.md section 11); never send it over WiFi")
    return 0


def _cmd_fingerprint(args: argparse.Namespace) -> int:
    print(fingerprint(_key(args)))
    return 0


def _cmd_sizes(args: argparse.Namespace) -> int:
    t = default_table()
    rows = []
    for m in t.messages:
        var = m.variable
        row = {"type": m.name, "id": m.id, "from": m.sender, "delivery": m.delivery,
               "frame_bytes": frame_size(m.name),
               "max_frame_bytes": frame_size(m.name, var.max) if var else frame_size(m.name)}
        if var:
            row["per_item_bytes"] = m.element_size
            row["variable_field"] = var.name
        rows.append(row)
    if args.json:
        print(json.dumps({"table_hash": t.hash, "messages": rows}))
        return 0
    print(f"table hash 0x{t.hash:08x} ({t.source})")
    print(f"{'message':<15}{'id':>3}  {'from':<7}{'delivery':<9}{'bytes':>6}  variable part")
    for r in rows:
        extra = (f"+{r['per_item_bytes']} per {r['variable_field']} item, up to {r['max_frame_bytes']}"
                 if "variable_field" in r else "")
        print(f"{r['type']:<15}{r['id']:>3}  {r['from']:<7}{r['delivery']:<9}{r['frame_bytes']:>6}  {extra}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of `tensegrity-proto`."""
    p = argparse.ArgumentParser(prog="tensegrity-proto",
                                description="Encode, decode and size frames of the tensegrity strut protocol "
                                            "(protocol/SPEC.md), and create robot keys. The key comes from "
                                            "--key-hex, --key-file or the environment variable TG_KEY_HEX.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    e = sub.add_parser("encode", help="read FRAME_JSON, print the frame as hex",
                       description="Read one frame as FRAME_JSON and print its wire bytes as lowercase hex.")
    _add_key_options(e)
    e.add_argument("input", nargs="?", metavar="FILE|-", help="FRAME_JSON file, or - (default) for stdin")
    e.set_defaults(func=_cmd_encode)
    d = sub.add_parser("decode", help="read a frame as hex, print FRAME_JSON",
                       description="Check and decode one frame (hex) in the order of SPEC section 2 and print "
                                   "it as FRAME_JSON on one line. No replay guard: one frame has no history.")
    _add_key_options(d)
    d.add_argument("--table-hash", metavar="U32",
                   help=f"the receiver's table hash (decimal or 0x hex; default: this table's "
                        f"0x{default_table().hash:08x})")
    d.add_argument("hex", nargs="?", metavar="HEX|-", help="the frame as hex (whitespace ignored), or - "
                                                           "(default) to read it from stdin")
    d.set_defaults(func=_cmd_decode)
    k = sub.add_parser("keygen", help="create a new 32-byte robot key file (mode 0600)",
                       description="Generate a random robot key and write it as 64 hex characters to a new file "
                                   "only its owner can read. Prints its fingerprint.")
    k.add_argument("out", metavar="PATH", help="key file to create")
    k.add_argument("--force", action="store_true", help="replace an existing file (the old key is lost)")
    k.set_defaults(func=_cmd_keygen)
    f = sub.add_parser("fingerprint", help="print the fingerprint of a key (safe to log)",
                       description="Print the 16-hex-character fingerprint of the key (BLAKE2s-64 keyed with it "
                                   "over a fixed text), so two key files can be compared without showing "
                                   "either key.")
    _add_key_options(f)
    f.set_defaults(func=_cmd_fingerprint)
    s = sub.add_parser("sizes", help="print the frame size of every message type",
                       description="Print each message's frame size in bytes (header, payload and MAC).")
    s.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    s.set_defaults(func=_cmd_sizes)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except UsageError as exc:
        print(f"error: USAGE: {exc}", file=sys.stderr)
        return 2
    except ProtocolError as exc:
        print(f"error: {exc.code}: {exc.message}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
