"""The MAC primitive: BLAKE2s as RFC 7693 and the BLAKE2 reference KAT define it, and the frame MAC
built from it (SPEC section 4)."""
import hashlib

import pytest
from tensegrity_protocol import Frame, Header, ProtocolError, compute_mac, decode, default_table, encode

# RFC 7693, Appendix B: BLAKE2s-256("abc").
RFC7693_ABC = "508c5e8c327c14e2e1a72ba34eeb452f37458b209ed63a294d999b4c86675982"

# Keyed KAT of the BLAKE2 reference package (github.com/BLAKE2/BLAKE2, testvectors/blake2s-kat.txt
# and blake2-kat.json; also printed at blake2.net/blake2s-test.txt): key = bytes 0x00..0x1f,
# message = bytes 0x00..(n-1), 32-byte digest. Found quoted identically in Bouncy Castle's
# Blake2sDigestTest and golang.org/x/crypto-style blake2s tests via the search tool.
KEYED_KAT = {
    0: "48a8997da407876b3d79c0d92325ad3b89cbb754d86ab71aee047ad345fd2c49",
    1: "40d15fee7c328830166ac3f918650f807e7e01e177258cdc0a39b11f598066f1",
    2: "6bb71300644cd3991b26ccd4d274acd1adeab8b1d7914546c1198bbe9fc9d803",
    11: "e33c4c9bd0cc7e45c80e65c77fa5997fec7002738541509e68a9423891e822a3",
    63: "c65382513f07460da39833cb666c5ed82e61b9e998f4b0c4287cee56c3cc9bcd",
    64: "8975b0577fd35566d750b362b0897a26c399136df07bababbde6203ff2954ed4",
    65: "21fe0ceb0052be7fb0f004187cacd7de67fa6eb0938d927677f2398c132317a8",
}
KEY = bytes(range(32))


def test_rfc7693_abc():
    assert hashlib.blake2s(b"abc").hexdigest() == RFC7693_ABC


@pytest.mark.parametrize("n", sorted(KEYED_KAT))
def test_keyed_kat(n):
    assert hashlib.blake2s(bytes(range(n)), key=KEY).hexdigest() == KEYED_KAT[n]


def test_frame_mac_is_blake2s_64_over_hash_and_body():
    body = bytes(range(22)) + b"payload"
    th = default_table().hash
    mac = compute_mac(KEY, th, body)
    assert mac == hashlib.blake2s(th.to_bytes(4, "little") + body, digest_size=8, key=KEY).digest()
    # digest_size is in the parameter block: the MAC is not the first 8 bytes of BLAKE2s-256
    assert mac != hashlib.blake2s(th.to_bytes(4, "little") + body, key=KEY).digest()[:8]
    assert compute_mac(KEY, th ^ 1, body) != mac, "the table hash seeds the MAC"


def test_encoded_frame_ends_with_its_mac():
    wire = encode(Frame(Header("HEARTBEAT", 0, 15, 1, 0, 0, 9, 1), {"base_time_ms": 5}), KEY)
    th = default_table().hash
    assert wire[-8:] == hashlib.blake2s(th.to_bytes(4, "little") + wire[:-8], digest_size=8, key=KEY).digest()


def test_key_must_be_32_bytes():
    with pytest.raises(ProtocolError) as err:
        compute_mac(KEY[:31], 0, b"")
    assert "32" in err.value.message


def test_wrong_key_is_bad_mac():
    wire = encode(Frame(Header("ARM", 0, 1, 1, 0, 1, 9, 1), {}), KEY)
    with pytest.raises(ProtocolError) as err:
        decode(wire, bytes(32))
    assert err.value.code == "BAD_MAC"
