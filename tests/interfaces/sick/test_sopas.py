"""SOPAS message heads: command types, names, reads by index, error replies."""

from __future__ import annotations

import pytest

from safecobot.errors import InputTypeError, ProtocolError
from safecobot.interfaces.sick.framing import Dialect, Frame
from safecobot.interfaces.sick.sopas import (
    SOPAS_ERRORS,
    build_payload,
    parse_message,
    read_sopas_error,
    sopas_error_name,
)

A, B = Dialect.COLA_A, Dialect.COLA_B


def test_error_table_matches_the_spec():
    assert len(SOPAS_ERRORS) == 27
    assert sopas_error_name(0) == "Sopas_Ok"
    assert sopas_error_name(1) == "Sopas_Error_METHODIN_ACCESSDENIED"
    assert sopas_error_name(12) == "Sopas_Error_UNKNOWN_COLA_COMMAND"
    assert sopas_error_name(26) == "Sopas_Error_ComplexArraysNotSupported"
    assert "unknown" in sopas_error_name(99)


def test_name_and_parameters():
    m = parse_message(Frame(A, b"sMN SetAccessMode 03 F4724744"))
    assert (m.kind, m.name, m.body) == ("sMN", "SetAccessMode", b"03 F4724744")
    assert m.reader().uint(8, "level") == 3
    m = parse_message(Frame(B, b"sMN SetAccessMode \x03\xf4\x72\x47\x44"))
    assert m.body == b"\x03\xf4\x72\x47\x44" and m.body_offset == 8 + 18
    assert m.reader().uint(8, "level") == 3 and m.reader().uint(8, "x") == 3
    m = parse_message(Frame(B, b"sWA EIHstCola "))  # the device's binary sWA: trailing space
    assert (m.kind, m.name, m.body) == ("sWA", "EIHstCola", b"")
    assert parse_message(Frame(A, b"sRN LMDscandata")).body == b""
    assert "SetAccessMode" in str(parse_message(Frame(B, b"sMN SetAccessMode \x03")))


def test_reads_by_index():
    for raw in (b"sRI0", b"sRI 0"):  # uos/sick_tim sends sRI0
        m = parse_message(Frame(A, raw))
        assert (m.kind, m.name, m.body) == ("sRI", "0", b"")
    m = parse_message(Frame(B, b"sRI\x00\x00"))
    assert (m.kind, m.name) == ("sRI", "0")
    m = parse_message(Frame(A, b"sRA 0 6 TiM561 5 V2.60"))
    assert (m.kind, m.name, m.body) == ("sRA", "0", b"6 TiM561 5 V2.60")
    m = parse_message(Frame(B, b"sRA\x00\x00\x00\x06TiM561"))
    assert (m.kind, m.name, m.body) == ("sRA", "0", b"\x00\x06TiM561")
    assert parse_message(Frame(A, b"sRA DeviceIdent 6 TiM561")).name == "DeviceIdent"


def test_error_replies_in_both_dialects():
    a = parse_message(Frame(A, b"sFA 11"))
    assert a.kind == "sFA" and read_sopas_error(a) == 0x11
    b = parse_message(Frame(B, build_payload("sFA", "", b"\x00\x0c", B)))
    assert build_payload("sFA", "", b"\x00\x0c", B) == b"sFA\x00\x0c"
    assert read_sopas_error(b) == 12
    assert read_sopas_error(parse_message(Frame(B, b"sFA\x05"))) == 5


@pytest.mark.parametrize(
    "payload",
    [b"", b"hello", b"SRN x", b"sRNLMDscandata", b"sRN 9abc", b"sRN " + b"x" * 80, b"sRI", b"sRI zz", b"sRN Bad-Name"],
)
def test_malformed_heads_raise_protocol_error(payload):
    with pytest.raises(ProtocolError):
        parse_message(Frame(A, payload))


def test_build_payload():
    assert build_payload("sRN", "LMDscandata", b"", A) == b"sRN LMDscandata"
    assert build_payload("sEN", "LMDscandata", b"1", A) == b"sEN LMDscandata 1"
    assert build_payload("sEN", "LMDscandata", b"\x01", B) == b"sEN LMDscandata \x01"
    assert build_payload("sWA", "LMPoutputRange", b"", B, trailing_space=True) == b"sWA LMPoutputRange "
    assert build_payload("sFA", "", b"5", A) == b"sFA 5"
    with pytest.raises(InputTypeError):
        parse_message(b"sRN x")
