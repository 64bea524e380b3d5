"""uavcov.cdr: the fleet's types read from idl/uavcov.idl and their plain CDR, in Python. The
fleet tests (test_outside_agent.py) check it against Fast DDS's own encoding on the wire;
these check its rules and its refusals."""
import struct

import pytest

from uavcov import cdr

T = cdr.Types.from_file()
M = "uavcov::msg::"


def stamp(**kw):
    return {"run": 7, "episode": 3, "tick": -1, "sender": 2, **kw}


def request():
    return {"header": stamp(sender=-1, tick=41), "agent": 1, "round": 0, "reason": 0, "x": 12.5, "y": -3.25,
            "coverings": list(range(-1, 9)), "arrival_coverings": -1, "alive": [7],
            "neighbours": [{"id": 0, "current": {"row": 1, "col": 2}, "next": {"row": -1, "col": -1},
                            "gamma_map": [2**64 - 1, 5]}]}


def test_the_idl_is_read_whole():
    assert T.enum(M + "RequestReason") == ["REASON_REACHED", "REASON_CONFLICT", "REASON_KILLED"]
    names = [m for m, _ in T.members(M + "GammaDecision")]
    assert names == ["header", "round", "action", "target", "decision_case", "restricted", "gamma_map"]
    # Every struct the fleet sends is there.
    for t in ("Join", "EpisodeControl", "DecisionRequest", "GammaDecision", "EpisodicReward", "AgentStatus",
              "Heartbeat", "EpisodeReport", "WorldStates", "XiQuery", "XiAnswer"):
        assert T.types[M + t][0] == "struct"


def test_a_sample_survives_encode_and_decode():
    r = request()
    assert T.decode(M + "DecisionRequest", T.encode(M + "DecisionRequest", r)) == r
    j = {"header": stamp(run=0), "protocol": 11, "build": "uavcov 0.1.0 αβ", "pid": 4242, "host": "h",
         "algo": "miq", "ready": True, "scenario_hash": 2**64 - 2, "keys": ["seed=1", "area.width=50"]}
    assert T.decode(M + "Join", T.encode(M + "Join", j)) == j


def test_members_are_aligned_to_their_own_size_after_the_header():
    b = T.encode(M + "Join", {"header": stamp(run=0x0102030405060708), "protocol": 11, "build": "", "pid": 1,
                              "host": "", "algo": "", "ready": False, "scenario_hash": 9, "keys": []})
    assert b[:4] == b"\x00\x01\x00\x00"  # CDR_LE
    assert struct.unpack_from("<QIiH", b, 4) == (0x0102030405060708, 3, -1, 2)
    # sender (2 bytes at 16) is followed by 2 bytes of padding before the 4-byte protocol.
    assert struct.unpack_from("<I", b, 4 + 20)[0] == 11


def test_big_endian_samples_are_read_too():
    body = struct.pack(">QIih", 5, 1, 2, -2) + bytes(6) + struct.pack(">Q", 99)  # since: 8-aligned at 24
    h = T.decode(M + "Heartbeat", b"\x00\x00\x00\x00" + body)
    assert h == {"header": {"run": 5, "episode": 1, "tick": 2, "sender": -2}, "since": 99}


@pytest.mark.parametrize("mangle, says", [
    (lambda b: b[:40], "short"),
    (lambda b: b"\x00\x07" + b[2:], "encapsulation 0x0007 is not plain CDR"),
    (lambda b: b[:4], "short"),
])
def test_a_sample_that_does_not_decode_is_refused_naming_why(mangle, says):
    b = T.encode(M + "DecisionRequest", request())
    with pytest.raises(cdr.CdrError, match=says):
        T.decode(M + "DecisionRequest", mangle(b))


def test_bounds_and_enums_are_the_idls():
    r = request()
    r["alive"] = [0] * 17  # sequence<unsigned long long, 16>
    with pytest.raises(cdr.CdrError, match="alive: 17 elements, bound 16"):
        T.encode(M + "DecisionRequest", r)
    b = bytearray(T.encode(M + "DecisionRequest", request()))
    # The reason (a 4-byte enum after header, agent and round) set to 7: no such RequestReason.
    struct.pack_into("<I", b, 4 + 24, 7)
    with pytest.raises(cdr.CdrError, match="reason: 7 is not a value of uavcov::msg::RequestReason"):
        T.decode(M + "DecisionRequest", bytes(b))
    # A sequence length beyond its bound, as a hostile sender would write it.
    b = bytearray(T.encode(M + "DecisionRequest", request()))
    off = 4 + 24 + 4 + 4 + 16 + 40 + 4  # to alive's length (8-aligned: x at 32)
    assert struct.unpack_from("<I", b, off)[0] == 1
    struct.pack_into("<I", b, off, 1 << 30)
    with pytest.raises(cdr.CdrError, match="alive: 1073741824 elements, bound 16"):
        T.decode(M + "DecisionRequest", bytes(b))


def test_a_missing_member_or_a_wrong_value_is_named():
    r = request()
    del r["round"]
    with pytest.raises(cdr.CdrError, match="member 'round' is missing"):
        T.encode(M + "DecisionRequest", r)
    r = request()
    r["agent"] = 1 << 20  # a short
    with pytest.raises(cdr.CdrError, match="agent"):
        T.encode(M + "DecisionRequest", r)


def test_idl_this_reader_does_not_read_is_refused_with_its_line():
    with pytest.raises(cdr.CdrError, match=r"x.idl:3: 'union' is not read"):
        cdr.Types("module m {\n struct A { long a; };\n union U switch (long) { case 1: long b; };\n};", "x.idl")
    with pytest.raises(cdr.CdrError, match=r"x.idl:1: type 'B' is not defined"):
        cdr.Types("struct A { B b; };", "x.idl")
