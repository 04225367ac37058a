"""Meter drivers: the published T-10 / CL-200A / LS-100 frames, and the real pyserial client
against simulated meters on a pseudo-terminal (POSIX) with faults.

The worked frames are transcribed from the manufacturer's communication specifications as
quoted in ../shared/protocols.md (independent published facts), not produced by the driver.
"""

import math
import sys
import time

import pytest

from skylight_addon.devices.meters import (LS100Meter, MeterError, MeterProtocolError,
                                           MeterTimeout, T10Meter, meter_class, open_meter)
from skylight_addon.devices.meters import ls100 as ls
from skylight_addon.devices.meters import t10

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")

FAST = {"timeout_s": 0.15, "retries": 1}


def _sims():
    from tests.simulators.ls100 import LS100Simulator
    from tests.simulators.t10 import T10Simulator

    return T10Simulator, LS100Simulator


# -- T-10 frames from the specification -------------------------------------------------------
@pytest.mark.parametrize("args, frame_hex", [
    ((0, "54", "1   "), "02 30 30 35 34 31 20 20 20 03 31 33 0D 0A"),
    ((0, "10", "0200"), "02" + b"00100200".hex() + "03" + b"00".hex() + "0D0A"),
    ((99, "55", "1  0"), "02" + b"99551  0".hex() + "03" + b"02".hex() + "0D0A"),
    ((99, "55", "0  0"), "02" + b"99550  0".hex() + "03" + b"03".hex() + "0D0A"),
    ((0, "28", "    "), "02" + b"0028    ".hex() + "03" + b"09".hex() + "0D0A"),
])
def test_t10_frames_match_the_specification(args, frame_hex):
    """build_frame against the worked frames of the T-10 communication specification."""
    assert t10.build_frame(*args) == bytes.fromhex(frame_hex.replace(" ", ""))


def test_t10_parses_the_published_replies_with_either_hex_case():
    """The PC-mode reply (BCC 02) and the CL-200A example reply (BCC 1F; Ev 27.3 lx, x 0.4545,
    y 0.4499 in the specification) decode as published, with upper or lower case BCC."""
    assert t10.parse_frame(b"\x020054    \x0302\r\n") == (0, "54", "    ", [])
    reply = b"\x0200021 10+ 2733+45450+44990\x031F\r\n"
    for frame in (reply, reply.replace(b"1F", b"1f")):
        head, command, status, blocks = t10.parse_frame(frame)
        assert (head, command, status) == (0, "02", "1 10")
        values = [t10.decode_data_block(b) for b in blocks]
        assert values == pytest.approx([27.3, 0.4545, 0.4499])
    with pytest.raises(MeterProtocolError, match="checksum"):
        t10.parse_frame(reply.replace(b"1F", b"1E"))


def test_t10_data_block_and_status_decoding():
    """Data block +12344 = 1234 lx and blanks = no value; status characters per the spec."""
    assert t10.decode_data_block("+12344") == 1234.0
    assert t10.decode_data_block("-50001") == pytest.approx(-5.0)
    assert t10.decode_data_block("      ") is None
    assert t10.decode_status("0 30") == {"held": False, "error": None, "range": 3,
                                         "low_battery": False}
    assert t10.decode_status("1540")["error"] == "over range"
    assert t10.decode_status("1540")["held"] is True
    assert t10.decode_status("0101")["error"] == "head off"
    assert t10.decode_status("0203")["error"] == "EEPROM error 1"
    assert t10.decode_status("0333")["error"] == "EEPROM error 2"
    assert t10.decode_status("0731")["low_battery"] is True


# -- LS-100 replies from the manual -----------------------------------------------------------
def test_ls100_parses_the_manual_example_with_or_without_the_space():
    """``OK00, CfPH125.35`` (manual): CONT, fL, PRESET, held; 125.35 fL = 429.5 cd/m2
    (1 fL = 1/pi cd/ft2 = 3.4263 cd/m2)."""
    for line in (b"OK00, CfPH125.35\r\n", b"OK00,CfPH125.35\r\n"):
        code, status, value = ls.parse_reply(line)
        assert (code, status, value) == ("OK00", "CfPH", "125.35")
    assert ls.decode_status("CfPH") == {"mode": "cont", "unit": "fL", "ccf_mode": "preset",
                                        "held": True}
    assert ls.CD_M2_PER_FOOT_LAMBERT == pytest.approx(1 / math.pi / 0.3048**2, rel=1e-9)
    assert ls.parse_reply(b"ER10\r\n")[0] == "ER10"
    with pytest.raises(MeterProtocolError):
        ls.parse_reply(b"\x00zz\r\n")


# -- the real pyserial client against the simulators ----------------------------------------------
def test_t10a_over_pty_several_heads_ranges_and_status():
    """Values, auto ranges (range limits of the spec), head off, over range, low battery."""
    T10, _ = _sims()
    with T10(lux=lambda head, t: [23456.0, 12.34][head], heads=(0, 1)) as sim:
        with T10Meter(sim.port, heads=(0, 1, 2), pc_mode_wait_s=0.0, **FAST) as meter:
            assert sim.pc_mode
            first, second, absent = meter.read_all()
            assert first.value == pytest.approx(23460.0) and first.range == 4
            assert second.value == pytest.approx(12.34) and second.range == 1
            assert absent.value is None and absent.status == "head off" and not absent.ok
            sim.low_battery = True
            assert meter.read().status == "low battery" and meter.read().ok
            sim.low_battery, sim.over_range = False, True
            reading = meter.read()
            assert reading.value is None and reading.status == "over range"
            assert len(meter.readings) == 6
            assert all(r.time.endswith("+00:00") for r in meter.readings)


def test_t10a_rereads_while_the_auto_range_settles():
    """After a range change the driver waits and reads again until the range is stable."""
    T10, _ = _sims()
    with T10(lux=100.0) as sim:
        with T10Meter(sim.port, pc_mode_wait_s=0.0, range_settle_s=0.01, **FAST) as meter:
            assert meter.read().range == 2
            sim.lux = 5000.0
            reading = meter.read()
            assert reading.range == 4 and reading.value == pytest.approx(5000.0)
            assert any("range changed 2 -> 4" in line for line in meter.log)
            assert [r.range for r in meter.readings] == [2, 4]


@pytest.mark.parametrize("fault", ["noise", "noise with STX", "drop", "delay", "corrupt"])
def test_t10a_recovers_from_one_fault(fault):
    """Garbage bytes (even one that looks like STX) are skipped without a retry; a dropped, late
    or wrongly checksummed reply is retried."""
    T10, _ = _sims()
    noise = fault.startswith("noise")
    with T10(lux=321.0, lower_bcc=noise) as sim:
        sim.delay_s = 0.1  # later than usual, within the timeout
        if fault == "noise with STX":
            sim.noise_bytes = b"\x7f\x02#0010garbage"
        options = dict(FAST, retries=0) if noise else FAST
        with T10Meter(sim.port, pc_mode_wait_s=0.0, **options) as meter:
            sim.fault("noise" if noise else fault)
            assert meter.read().value == pytest.approx(321.0)


def test_t10a_persistent_wrong_bcc_and_silence_are_clear_errors_not_hangs():
    """Every reply corrupted -> MeterProtocolError; meter gone silent -> MeterTimeout, both
    within the bounded retries x timeout."""
    T10, _ = _sims()
    with T10(lux=321.0) as sim:
        with T10Meter(sim.port, pc_mode_wait_s=0.0, **FAST) as meter:
            sim.fault("corrupt", 5)
            with pytest.raises(MeterProtocolError, match="checksum"):
                meter.read()
            sim.fault("silent", 0)
            start = time.monotonic()
            with pytest.raises(MeterTimeout, match="did not answer"):
                meter.read()
            assert time.monotonic() - start < 1.0
            assert meter.readings == []
    with pytest.raises(MeterError, match="cannot open serial port"):
        T10Meter("/dev/nonexistent-skylight-port", **FAST).open()


def test_t10a_silent_mid_session():
    """Readings before the meter went silent are kept; the next one fails clearly."""
    T10, _ = _sims()
    with T10(lux=800.0) as sim:
        with T10Meter(sim.port, pc_mode_wait_s=0.0, **FAST) as meter:
            sim.fault("silent", 2)
            meter.read(), meter.read()
            with pytest.raises(MeterTimeout):
                meter.read()
            assert [r.value for r in meter.readings] == [800.0, 800.0]


def test_ls100_over_pty_modes_units_errors():
    """MDS retried until OK00, MES in cd/m2 and fL, ER10 over range, ER30 a clear error."""
    _, LS100 = _sims()
    with LS100(luminance=125.35, space_after_comma=True) as sim:
        sim.ignore_first_mds = 2
        meter = open_meter("ls100", sim.port, **FAST)
        assert sim.mode == 4 and sim.requests[-1] == b"MDS,04\r\n"
        assert meter.read().value == pytest.approx(125.35)
        sim.foot_lambert = True
        assert meter.read().value == pytest.approx(125.35, abs=0.02)
        sim.fault("noise")
        sim.fault("corrupt")
        reading = meter.read()
        assert reading.unit == "cd/m2" and reading.value == pytest.approx(125.35, abs=0.02)
        sim.error = "ER10"
        assert meter.read().status == "over range"
        sim.error = "ER30"
        with pytest.raises(ls.LS100Error, match="battery"):
            meter.read()
        sim.error = None
        sim.fault("silent", 0)
        with pytest.raises(MeterTimeout):
            meter.read()
        meter.close()


def test_ls100_not_in_communication_mode():
    """A meter that never accepts MDS: a message that says to hold F at power-on; one that
    does not answer at all says so after the retries (1 + 1 timeouts of 0.15 s), not after
    all ten MDS attempts."""
    _, LS100 = _sims()
    with LS100() as sim:
        sim.ignore_first_mds = 100
        with pytest.raises(MeterError, match="holding F"):
            LS100Meter(sim.port, mode_attempts=3, **FAST).open()
    with LS100() as sim:
        sim.fault("silent", 0)
        start = time.monotonic()
        with pytest.raises(MeterError, match="did not answer.*holding F"):
            LS100Meter(sim.port, **FAST).open()
        assert time.monotonic() - start < 0.6
        assert sim.requests == [b"MDS,04\r\n"] * 2


def test_meter_registry():
    assert meter_class("T10A") is T10Meter and meter_class("ls110") is LS100Meter
    with pytest.raises(MeterError, match="t10a"):
        meter_class("cl200")
    assert T10Meter("x").describe() == {"model": "t10a", "unit": "lx", "port": "x"}
    with pytest.raises(MeterError, match="at least one"):
        T10Meter("x", heads=())
    with pytest.raises(MeterError, match="0..29"):
        T10Meter("x", heads=(30,))
