"""ScanDataConfig (LMDscandatacfg): wire layout in both dialects and the device's checks."""

from __future__ import annotations

import pytest

from safecobot.errors import TelegramError
from safecobot.interfaces.sick.codec import BinaryReader, BinaryWriter, TokenReader, TokenWriter
from safecobot.interfaces.sick.scancfg import ScanDataConfig

SICK_SCAN_XD = ScanDataConfig(remission=1, time=1)  # "01 00 1 0 0 00 00 0 0 0 1 1", sick_scan_xd's default


def test_layout_matches_the_real_device_log():
    w = BinaryWriter()
    SICK_SCAN_XD.write(w)
    assert w.payload() == bytes.fromhex("01 00 01 00 00 00 00 00 00 00 01 00 01")  # 13 bytes
    assert ScanDataConfig.read(TokenReader(b"01 00 1 0 0 00 00 0 0 0 1 1")) == SICK_SCAN_XD
    t = TokenWriter()
    SICK_SCAN_XD.write(t)
    assert t.payload() == b"1 0 1 0 0 0 0 0 0 0 1 1"
    assert ScanDataConfig.read(BinaryReader(w.payload())) == SICK_SCAN_XD


def test_wrong_counts_raise():
    with pytest.raises(TelegramError) as info:
        ScanDataConfig.read(TokenReader(b"01 00 1 0 0 00 00 0 0 0 1"))
    assert info.value.field == "output rate" and info.value.reason == "truncated"
    with pytest.raises(TelegramError) as info:
        ScanDataConfig.read(TokenReader(b"01 00 1 0 0 00 00 0 0 0 1 1 1"))
    assert info.value.reason == "trailing"


@pytest.mark.parametrize(
    "cfg, ok",
    [
        (ScanDataConfig(), True),
        (SICK_SCAN_XD, True),
        (ScanDataConfig(remission=1, resolution=1, device_name=1, comment=1, time=1, output_rate=5), True),
        (ScanDataConfig(channel=(3, 0)), False),
        (ScanDataConfig(remission=2), False),
        (ScanDataConfig(unit=1), False),
        (ScanDataConfig(encoder=(1, 0)), False),
        (ScanDataConfig(position=1), False),
        (ScanDataConfig(output_rate=0), False),
    ],
)
def test_what_a_tim5xx_accepts(cfg, ok):
    assert (cfg.problem() is None) == ok
