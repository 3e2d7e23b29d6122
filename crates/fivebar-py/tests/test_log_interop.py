"""The simulator's logs read by the official MCAP reader (CRCs validated), every message
valid against its channel's JSON Schema (jsonschema), the record channel equal to the run's
series, and the scene against Foxglove's own schema."""

import json

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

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
        counts = summary.statistics.channel_message_counts
        assert counts[topics["/record"].id] == len(run.series)
        seen = {"/record": 0, "/scene": 0}
        for schema, channel, message in reader.iter_messages():
            seen[channel.topic] += 1
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        assert seen["/record"] == len(run.series)
        assert seen["/scene"] == counts[topics["/scene"].id]


def test_every_message_matches_its_schema_and_the_series(run):
    with open(run.log, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        validators = {}
        rows = []
        for schema, channel, message in reader.iter_messages():
            if channel.topic not in validators:
                doc = json.loads(schema.data)
                assert doc["title"] == schema.name
                cls = jsonschema.validators.validator_for(doc)
                cls.check_schema(doc)
                validators[channel.topic] = cls(doc)
            msg = json.loads(message.data)
            validators[channel.topic].validate(msg)
            if channel.topic == "/record":
                rows.append(msg)
                assert message.log_time == round(msg["t"] * 1e9)
    assert [n for n, *_ in fivebar.Series.columns()] == list(fivebar.Series.names())
    for name, unit, doc, dtype in fivebar.Series.columns():
        column = np.array([r[name] for r in rows], dtype=dtype)
        np.testing.assert_array_equal(column, getattr(run.series, name), err_msg=name)
    scene_schema = validators["/scene"].schema
    assert scene_schema["title"] == "foxglove.SceneUpdate"


def test_a_flipped_byte_in_a_chunk_fails_the_crc(run, tmp_path):
    """A corrupt chunk is caught by the official reader's CRC check."""
    data = bytearray(run.log.read_bytes())
    with open(run.log, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    middle = chunks[len(chunks) // 2]
    at = middle.chunk_start_offset + middle.chunk_length - 20
    data[at] ^= 0xFF
    bad = tmp_path / "corrupt.mcap"
    bad.write_bytes(bytes(data))
    with open(bad, "rb") as f, pytest.raises(Exception):
        for _ in make_reader(f, validate_crcs=True).iter_messages():
            pass
