"""The frame codec of formats §1: commands, answers, output mode, data payloads, units."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from pdr.errors import PdrError
from pdr.inemo import protocol as p
from pdr.inemo import units
from pdr.inemo.data import Ahrs, SensorSample, layout, layout_of, payload_sizes
from pdr.inemo.errors import ProtocolError
from pdr.inemo.output_mode import ALL_SENSORS, RATE_CODES, OutputMode, Sensor


def test_um1017_examples() -> None:
    assert p.connect().encode() == bytes.fromhex("200100")
    assert p.ack(p.MessageId.CONNECT).encode() == bytes.fromhex("800100")
    assert p.nack(p.MessageId.CONNECT, p.NackCode.OUT_OF_RANGE).encode() == \
        bytes.fromhex("c0020002")


@pytest.mark.parametrize(("frame", "expected"), [
    (p.disconnect(), "200101"), (p.reset_board(), "200102"), (p.enter_dfu(), "200103"),
    (p.trace(True), "20020701"), (p.led(False), "20020800"), (p.get_device_mode(), "200110"),
    (p.get_mcu_id(), "200112"), (p.get_firmware_version(), "200113"),
    (p.get_hardware_version(), "200114"), (p.identify(), "200115"),
    (p.get_ahrs_library(), "200117"), (p.get_libraries(), "200118"),
    (p.set_sensor_parameter(p.SensorId.GYRO_YAW, 2, b"\x05"), "2004200302" "05"),
    (p.get_sensor_parameter(p.SensorId.MAG, 1), "20032101" "01"),
    (p.restore_default_parameter(p.SensorId.TEMPERATURE, 0), "20032205" "00"),
    (p.set_output_mode(OutputMode()), "2005501f180000"), (p.get_output_mode(), "200151"),
    (p.start_acquisition(), "200152"), (p.stop_acquisition(), "200153"),
])
def test_every_host_command_encodes_as_documented(frame: p.Frame, expected: str) -> None:
    assert frame.encode().hex() == expected
    assert frame.encode()[1] == len(frame.payload) + 1  # length counts the id byte


def test_nack_codes_and_meanings() -> None:
    assert [int(c) for c in p.NackCode] == [1, 2, 3, 4, 5]
    frame = p.nack(p.MessageId.START_ACQUISITION, p.NackCode.NOT_CONNECTED)
    assert p.nack_code(frame) == 5
    assert "not connected" in p.nack_meaning(5)
    assert p.nack_meaning(9) == "unknown error code 9"
    with pytest.raises(ProtocolError, match="not a NACK"):
        p.nack_code(p.ack(0))


def test_answer_decoders() -> None:
    assert p.decode_string(b"2.2\x00\x00") == "2.2"
    assert p.decode_mcu_id(bytes(range(12))) == "000102030405060708090a0b"
    assert p.decode_libraries(b"\x09") == p.Library.AHRS | p.Library.TRACE
    assert p.decode_sensor_parameter(b"\x01\x02\x03\x04") == p.SensorParameter(1, 2, b"\x03\x04")
    for bad, decode in ((bytes(11), p.decode_mcu_id), (b"", p.decode_libraries),
                        (b"\x01", p.decode_sensor_parameter), (b"", p.decode_flag)):
        with pytest.raises(ProtocolError):
            decode(bad)


def test_bad_command_values_are_protocol_errors() -> None:
    with pytest.raises(ProtocolError, match="sensor must be 0-255"):
        p.get_sensor_parameter(300, 0)  # type: ignore[arg-type]
    with pytest.raises(ProtocolError, match="at least one byte"):
        p.set_sensor_parameter(p.SensorId.ACC, 0, b"")
    assert issubclass(ProtocolError, PdrError)


def test_output_mode_default_and_round_trip() -> None:
    mode = OutputMode()
    assert mode.encode() == bytes.fromhex("1f180000")  # S 0x1F, 50 Hz (FQ 3), continuous
    for code, hz in RATE_CODES.items():
        m = OutputMode(sensors=Sensor.ACC | Sensor.MAG, raw=True, rate_hz=hz, samples=513)
        encoded = m.encode()
        assert encoded[1] == code << 3
        assert OutputMode.decode(encoded) == m
    ahrs = OutputMode(ahrs=True, rate_hz=400)
    assert ahrs.select_byte == 0x9F and ahrs.effective_rate_hz == 50


@pytest.mark.parametrize(("payload", "message"), [
    ("5f180000", "reserved bit 6"), ("1f1c0000", "not 0 .USB."), ("1f380000", "rate code 7"),
    ("1f58", "4 bytes"), ("1f980000", "bits 7-6"),
])
def test_output_mode_decode_errors(payload: str, message: str) -> None:
    with pytest.raises(ProtocolError, match=message):
        OutputMode.decode(bytes.fromhex(payload))


def test_output_mode_value_errors() -> None:
    with pytest.raises(ProtocolError, match="unsupported output rate 60 Hz; the board offers 1, "
                       "10, 25, 30, 50, 100, 400 Hz"):
        OutputMode(rate_hz=60)
    with pytest.raises(ProtocolError, match=r"0 \(continuous\) to 65535"):
        OutputMode(samples=70000)


def test_default_data_frame_is_27_bytes() -> None:
    codec = layout(ALL_SENSORS)
    assert codec.size == 24 and codec.frame_size == 27 and codec.length_byte == 0x19
    sample = SensorSample(counter=1, acc=(1, -2, 1000), gyro=(3, -4, 5), mag=(-6, 7, -8),
                          pressure=10132, temperature=-251)
    frame = p.data_frame(codec.encode(sample)).encode()
    assert frame[:3] == bytes.fromhex("401952")
    # big-endian fields in the documented order (formats §1)
    assert frame[3:] == struct.pack(">H3h3h3hHh", 1, 1, -2, 1000, 3, -4, 5, -6, 7, -8, 10132,
                                    -251)
    assert codec.decode(frame[3:]) == sample


@pytest.mark.parametrize("bits", range(32))
@pytest.mark.parametrize("ahrs", [False, True])
def test_every_sensor_subset_round_trips(bits: int, ahrs: bool) -> None:
    sensors = Sensor(bits)
    codec = layout(sensors, ahrs)
    expected_size = 2 + 6 * sum(s in sensors for s in (Sensor.ACC, Sensor.GYRO, Sensor.MAG)) \
        + 2 * (Sensor.PRESSURE in sensors) + 2 * (Sensor.TEMPERATURE in sensors) + 28 * ahrs
    assert codec.size == expected_size
    sample = SensorSample(
        counter=65535, acc=(-32768, 0, 32767) if Sensor.ACC in sensors else None,
        gyro=(1, 2, 3) if Sensor.GYRO in sensors else None,
        mag=(4, 5, 6) if Sensor.MAG in sensors else None,
        pressure=65535 if Sensor.PRESSURE in sensors else None,
        temperature=-1 if Sensor.TEMPERATURE in sensors else None,
        ahrs=Ahrs(1.5, -2.25, 180.0, (1.0, 0.0, -0.5, 0.25)) if ahrs else None)
    payload = codec.encode(sample)
    assert len(payload) == codec.size
    assert codec.decode(payload) == sample
    many = codec.decode_many(payload * 3)
    assert len(many) == 3 and list(many["counter"]) == [65535] * 3


def test_payload_sizes_cover_every_layout() -> None:
    assert layout(ALL_SENSORS, True).size + 3 <= p.MAX_FRAME_SIZE
    assert min(payload_sizes()) == 2 and max(payload_sizes()) == 24 + 28


def test_encode_rejects_missing_and_out_of_range_values() -> None:
    codec = layout_of(OutputMode())
    with pytest.raises(ProtocolError, match="sends gyro, but the sample has none"):
        codec.encode(SensorSample(counter=1, acc=(0, 0, 0)))
    with pytest.raises(ProtocolError, match=r"acc value 40000 is outside -32768\.\.32767"):
        codec.encode(SensorSample(1, (40000, 0, 0), (0, 0, 0), (0, 0, 0), 0, 0))
    with pytest.raises(ProtocolError, match="is 24 bytes, not 3"):
        codec.decode(b"abc")
    with pytest.raises(ProtocolError, match="not a whole number"):
        codec.decode_many(bytes(25))


def test_units_calibrated_to_si() -> None:
    assert units.ACC_MG.to_si([[0, 0, 1000]])[0, 2] == pytest.approx(9.80665)
    assert units.GYRO_DPS.to_si([[180, 0, 0]])[0, 0] == pytest.approx(math.pi)
    assert units.MAG_MGAUSS.to_si([[500, 0, 0]])[0, 0] == pytest.approx(50.0)  # 0.5 G = 50 µT
    assert units.PRESSURE_DECI_MBAR.to_si(10132) == pytest.approx(101320.0)  # Pa
    assert units.TEMPERATURE_DECI_C.to_si(-251) == pytest.approx(-25.1)


def test_units_raw_sensitivities() -> None:
    gyro = units.RAW_SCALES["gyro"].to_si([[413, 413, 462]])[0]
    np.testing.assert_allclose(np.degrees(gyro), [100.0, 100.0, 100.0])
    mag = units.RAW_SCALES["mag"].to_si([[1055, 1055, 950]])[0]
    np.testing.assert_allclose(mag, [100.0, 100.0, 100.0])  # 1 Gauss = 100 µT
    assert "pressure" not in units.RAW_SCALES and units.RAW_ASSUMPTIONS


def test_units_round_trip_integers_exactly() -> None:
    counts = np.arange(-2000, 2000, dtype=np.float64).reshape(-1, 1).repeat(3, axis=1)
    for scale in (units.ACC_MG, units.GYRO_DPS, units.MAG_MGAUSS):
        back = scale.from_si(scale.to_si(counts))
        np.testing.assert_array_equal(np.rint(back), counts)
        assert float(np.max(np.abs(back - counts))) < 1e-9
