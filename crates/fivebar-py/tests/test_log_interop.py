"""The simulator's logs read by the official readers: the MCAP reader with CRCs validated,
its summary and statistics against the run, the record decoded by the official protobuf
support (`mcap-protobuf-support`, from the descriptor the log carries) and equal to the
run's series as the log stores it, every scene message valid against Foxglove's own JSON
Schema (jsonschema), and damage reported as damage."""

import json
import pathlib

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import fivebar


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("interop") / "ct.mcap"
    sc = fivebar.Scenario.circle(fivebar.ComputedTorqueGains(), scored_turns=1)
    return fivebar.simulate(sc.replace(duration=2.2), log=path)


def test_official_reader_validates_crcs_and_counts(run):
    with open(run.log, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {"/record", "/scene"}
        encodings = {t: (c.message_encoding, summary.schemas[c.schema_id].encoding) for t, c in topics.items()}
        assert encodings == {"/record": ("protobuf", "protobuf"), "/scene": ("json", "jsonschema")}
        counts = summary.statistics.channel_message_counts
        assert counts[topics["/record"].id] == len(run.series)
        assert summary.statistics.message_start_time == 0
        assert summary.statistics.message_end_time == round(run.series.t[-1] * 1e9)
        # One chunk for the schemas, then one per simulated second, their time spans in order.
        spans = [(c.message_start_time, c.message_end_time) for c in summary.chunk_indexes[1:]]
        assert len(spans) == 3 and spans == sorted(spans)
        seen = {"/record": 0, "/scene": 0}
        for schema, channel, message in reader.iter_messages():
            seen[channel.topic] += 1
        assert seen["/record"] == len(run.series)
        assert seen["/scene"] == counts[topics["/scene"].id]


def test_the_record_decodes_with_the_official_protobuf_support(run):
    """Every record message, decoded from the log's own descriptor, holds every column at
    its tick: the encoder readings exactly, other values to their columns' steps, flags as
    they were; the time is the message's log time, to the nanosecond."""
    rows = []
    log_times = []
    with open(run.log, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(topics=["/record"]):
            assert schema.name == "fivebar.Record"
            log_times.append(message.log_time)
            rows.append(decoded)
    assert len(rows) == len(run.series)
    assert log_times == [round(t * 1e9) for t in run.series.t]
    # Every column a field but the time, which the log time carries; an encoder reading
    # also its count, just before it.
    stored = fivebar.Series.logged_dtypes()
    fields = [f.name for f in rows[0].DESCRIPTOR.fields]
    expected = []
    for n in fivebar.Series.names():
        expected += [n + "_count", n] if stored[n] == "counts" else [] if n == "t" else [n]
    assert fields == expected
    assert sum(s == "counts" for s in stored.values()) == 2
    logged = run.series.as_logged()
    steps = fivebar.Series.logged_resolutions()
    assert set(steps) == {n for n, _, _, d in fivebar.Series.columns() if d == "float64" and stored[n] == "float64"} - {"t"}
    # The encoder's count, in rad, from the run's own metadata.
    with open(run.log, "rb") as f:
        metadata = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    step = 2 * np.pi / int(metadata["fivebar.run"]["encoder_counts"])
    for name, unit, doc, dtype in fivebar.Series.columns():
        if name == "t":
            continue
        field = rows[0].DESCRIPTOR.fields_by_name[name]
        column = np.array([getattr(r, name) for r in rows], dtype=dtype)
        ours = getattr(run.series, name)
        if stored[name] == "counts":
            count = rows[0].DESCRIPTOR.fields_by_name[name + "_count"]
            assert count.type == count.TYPE_SINT64, name
            assert field.type == field.TYPE_DOUBLE, name
            # On the grid every reading is a count (its double unset), and exact.
            assert not column.any(), name
            counts = np.array([getattr(r, name + "_count") for r in rows], dtype=np.int64)
            assert np.abs(counts).max() > 0
            column = counts * step
            np.testing.assert_array_equal(column, ours, err_msg=name)
        elif dtype == "float64":
            assert field.type == field.TYPE_DOUBLE, name
            # Rounded to the nearest multiple of the column's step (numpy's own rounding,
            # halves to even, as the reference), and so within half a step of the series.
            q = steps[name]
            assert q == 2.0 ** np.round(np.log2(q)), name
            np.testing.assert_array_equal(column, np.round(ours / q) * q, err_msg=name)
            assert (np.abs(column - ours) <= 0.5 * q).all(), name
        else:
            assert field.type == field.TYPE_BOOL, name
            np.testing.assert_array_equal(column, ours, err_msg=name)
        np.testing.assert_array_equal(column, getattr(logged, name), err_msg=name)


#: Foxglove's own schema of the scene, as published (with its descriptions).
FOXGLOVE_SCENE_SCHEMA = (
    pathlib.Path(__file__).resolve().parents[2] / "fivebar-sim" / "schemas" / "foxglove.SceneUpdate.json"
)


def without_descriptions(schema):
    """A JSON Schema with its ``description`` annotations removed (a property of that name
    kept)."""
    if isinstance(schema, list):
        return [without_descriptions(x) for x in schema]
    if not isinstance(schema, dict):
        return schema
    out = {}
    for key, value in schema.items():
        if key == "description" and isinstance(value, str):
            continue
        if key == "properties" and isinstance(value, dict):
            out[key] = {name: without_descriptions(v) for name, v in value.items()}
        else:
            out[key] = without_descriptions(value)
    return out


def test_every_scene_message_matches_foxglove_schema(run):
    """The file's copy of the scene's schema is Foxglove's own without its descriptions,
    and every scene message validates against Foxglove's own, descriptions and all."""
    official = json.loads(FOXGLOVE_SCENE_SCHEMA.read_text())
    cls = jsonschema.validators.validator_for(official)
    cls.check_schema(official)
    validator = cls(official)
    with open(run.log, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        n = 0
        for schema, channel, message in reader.iter_messages(topics=["/scene"]):
            if n == 0:
                doc = json.loads(schema.data)
                assert doc["title"] == schema.name == "foxglove.SceneUpdate"
                assert doc == without_descriptions(official)
                assert "description" in json.dumps(official) and "description" not in schema.data.decode()
            validator.validate(json.loads(message.data))
            n += 1
    assert n > 0


def test_a_flipped_byte_in_a_middle_chunk_is_corruption(run, tmp_path):
    """A damaged chunk with more of the file after it is caught by the official reader's
    CRC check, and `read_run` reports it as corruption, not as a shorter run."""
    data = bytearray(run.log.read_bytes())
    with open(run.log, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    middle = chunks[len(chunks) // 2]
    at = middle.chunk_start_offset + middle.chunk_length // 2
    data[at] ^= 0xFF
    bad = tmp_path / "corrupt.mcap"
    bad.write_bytes(bytes(data))
    with open(bad, "rb") as f, pytest.raises(Exception):
        for _ in make_reader(f, validate_crcs=True).iter_messages():
            pass
    with pytest.raises(fivebar.SimulationError, match="corrupt"):
        fivebar.read_run(bad)
