# Copyright 2026 Inverse dynamics learner maintainers
#
# Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the following conditions are met:
#
#    * Redistributions of source code must retain the above copyright
#      notice, this list of conditions and the following disclaimer.
#
#    * Redistributions in binary form must reproduce the above copyright
#      notice, this list of conditions and the following disclaimer in the
#      documentation and/or other materials provided with the distribution.
#
#    * Neither the name of the Inverse dynamics learner maintainers nor the names of its
#      contributors may be used to endorse or promote products derived from
#      this software without specific prior written permission.
#
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
# AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
# IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE
# ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE
# LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
# CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
# SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
# INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN
# CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE)
# ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE
# POSSIBILITY OF SUCH DAMAGE.


"""Tests for inverse_dynamics_learner.recording: MCAP written like rosbag2, read back 3 ways."""

from __future__ import annotations

from collections import Counter, defaultdict
import io
import logging
from pathlib import Path
import warnings

from inverse_dynamics_learner import ros_messages as rm
from inverse_dynamics_learner.recording import (
    CONVENTION_TOPICS,
    McapRecorder,
    QOS_PROFILES,
    qos_yaml,
    read_messages,
    ReadStats,
    summarize,
)
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import MessageIndex
from mcap.stream_reader import StreamReader
from mcap.writer import Writer
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as RosbagsWriter
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from ruamel.yaml import YAML

with warnings.catch_warnings():  # the module warns that its ROS 1 docstring is deprecated
    warnings.simplefilter('ignore', DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

NAMES = [f'joint_{i}' for i in range(1, 7)]
DURATION_MS = 600  # 0.6 s: 3 topics at 1 kHz and 3 at 100 Hz


def _expected_run():
    """Deterministic messages of a short run: list of (topic, t_ns, msg)."""
    rng = np.random.default_rng(3)
    out = []
    for k in range(DURATION_MS):
        t = 1_000_000 * k + 17
        q, qd, tau = rng.normal(size=(3, 6))
        out.append(('/joint_states', t, rm.joint_state(t, NAMES, q, qd, tau)))
        out.append(('/clock', t, rm.clock(t)))
        out.append(('/effort_controller/commands', t, rm.float64_multiarray(tau)))
        if k % 10 == 0:
            pos, vel, acc = rng.normal(size=(3, 1, 6))
            ref = rm.joint_trajectory(t, NAMES, [10_000_000], pos, vel, acc)
            out.append(('/reference', t, ref))
            out.append(('/feedforward', t, rm.joint_trajectory(
                t, NAMES, [10_000_000], pos, vel, acc, efforts=rng.normal(size=(1, 6)))))
            out.append(('/learner/diagnostics', t, rm.diagnostic_array(
                t, 'learner', 'sim', {'basis_size': k // 10, 'noise': 0.01 * k})))
    return out


@pytest.fixture(scope='module')
def run_file(tmp_path_factory):
    path = tmp_path_factory.mktemp('rec') / 'run.mcap'
    expected = _expected_run()
    with McapRecorder(path, CONVENTION_TOPICS, chunk_size=16 * 1024,
                      custom_data={'seed': '3'}) as rec:
        for topic, t, msg in expected:
            rec.write(topic, msg, t)
    return path, expected


def _by_topic(expected):
    out = defaultdict(list)
    for topic, t, msg in expected:
        out[topic].append((t, rm.serialize(msg)))
    return out


def test_file_layout_is_rosbag2_mcap(run_file):
    path, expected = run_file
    info = summarize(path)
    assert info.profile == 'ros2'
    assert info.compression == {'zstd'} and info.chunk_count > 5
    assert info.message_count == len(expected)
    counts = Counter(topic for topic, _, _ in expected)
    assert {t: s.message_count for t, s in info.topics.items()} == dict(counts)
    assert {t: s.typename for t, s in info.topics.items()} == \
        {t: spec[0] for t, spec in CONVENTION_TOPICS.items()}
    with open(path, 'rb') as fh:
        summary = make_reader(fh).get_summary()
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == 'cdr' and schema.encoding == 'ros2msg'
        assert schema.data.decode() == rm.msgdef(schema.name)
        assert channel.metadata['topic_type_hash'] == rm.type_hash(schema.name)
        qos = parse_qos(channel.metadata['offered_qos_profiles'])  # rosbags' rosbag2 parser
        assert len(qos) == 1
        best_effort = channel.topic in ('/joint_states', '/clock')
        assert qos[0].reliability.name == ('BEST_EFFORT' if best_effort else 'RELIABLE')
        assert qos[0].depth == (5 if best_effort else 10)
        assert qos[0].deadline.sec == 9223372036


def test_rosbag2_metadata_record(run_file):
    path, expected = run_file
    meta = summarize(path).metadata['rosbag2']
    doc = YAML(typ='safe', pure=True).load(meta['serialized_metadata'])
    assert doc['version'] == 9 and doc['storage_identifier'] == 'mcap'
    assert doc['ros_distro'] == 'jazzy' and doc['custom_data'] == {'seed': '3'}
    assert doc['message_count'] == len(expected)
    assert doc['starting_time']['nanoseconds_since_epoch'] == 17
    assert doc['duration']['nanoseconds'] == (DURATION_MS - 1) * 1_000_000
    topics = {t['topic_metadata']['name']: t for t in doc['topics_with_message_count']}
    assert topics['/reference']['message_count'] == DURATION_MS // 10
    assert topics['/clock']['topic_metadata']['offered_qos_profiles'][0]['reliability'] \
        == 'best_effort'


def test_rosbag2_metadata_keeps_multiline_custom_data(tmp_path):
    text = 'learner:\n  ros__parameters:\n    note: "a\tb" \\ end\n'
    path = tmp_path / 'ml.mcap'
    with McapRecorder(path, CONVENTION_TOPICS, custom_data={'invdyn.config': text}) as rec:
        rec.write('/clock', rm.clock(5), 5)
    meta = summarize(path).metadata['rosbag2']
    doc = YAML(typ='safe', pure=True).load(meta['serialized_metadata'])
    assert doc['custom_data'] == {'invdyn.config': text}


def test_mcap_ros2_reader_decodes_with_the_schema_text(run_file):
    path, expected = run_file
    want = _by_topic(expected)
    got = defaultdict(list)
    for m in read_ros2_messages(str(path)):
        got[m.channel.topic].append((m.log_time_ns, m.ros_msg))
    assert set(got) == set(want)
    for topic, items in got.items():
        times = [t for t, _ in items]
        assert times == [t for t, _ in want[topic]]
        assert all(b > a for a, b in zip(times, times[1:], strict=False))
    js = [msg for _, msg in got['/joint_states']]
    for a, b in zip(js, [m for topic, _, m in expected if topic == '/joint_states'],
                    strict=True):
        assert list(a.name) == b.name
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.effort, b.effort)
        assert a.header.stamp.sec == b.header.stamp.sec
        assert a.header.stamp.nanosec == b.header.stamp.nanosec
    ff = got['/feedforward'][3][1]
    exp_ff = [m for topic, _, m in expected if topic == '/feedforward'][3]
    np.testing.assert_array_equal(ff.points[0].effort, exp_ff.points[0].effort)
    diag = got['/learner/diagnostics'][5][1]
    assert diag.status[0].values[0].key == 'basis_size' and diag.status[0].values[0].value == '5'


def test_rosbags_anyreader_opens_the_single_file(run_file):
    path, expected = run_file
    want = _by_topic(expected)
    got = defaultdict(list)
    with AnyReader([Path(path)]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            got[conn.topic].append((t, rm.serialize(msg)))  # re-encode: field values equal
    assert types == {t: spec[0] for t, spec in CONVENTION_TOPICS.items()}
    assert dict(got) == dict(want)


def test_read_messages_returns_what_was_written(run_file):
    path, expected = run_file
    got = list(read_messages(path, topics=['/joint_states', '/feedforward']))
    want = [(topic, t, rm.serialize(m)) for topic, t, m in expected
            if topic in ('/joint_states', '/feedforward')]
    assert [(g.topic, g.log_time_ns, rm.serialize(g.msg)) for g in got] == want
    assert {g.typename for g in got} == {rm.JOINT_STATE, rm.JOINT_TRAJECTORY}
    assert all(b.log_time_ns >= a.log_time_ns for a, b in zip(got, got[1:], strict=False))
    data = rm.parse_joint_state(got[0].msg, NAMES[::-1])  # parsers accept read messages
    np.testing.assert_array_equal(data.position, expected[0][2].position[::-1])
    with pytest.raises(ValueError, match='topics'):
        list(read_messages(path, topics='/clock'))


def test_truncated_file_keeps_every_complete_chunk(run_file, tmp_path):
    path, expected = run_file
    raw = path.read_bytes()
    with open(path, 'rb') as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    counts_before_cut = []
    for frac in (0.35, 0.8):
        cut = int(len(raw) * frac)
        cut_path = tmp_path / f'cut{frac}.mcap'
        cut_path.write_bytes(raw[:cut])
        # independent truth: messages in chunks whose records end before the cut
        complete = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut]
        n_complete = 0
        with open(path, 'rb') as fh:
            for c in complete:
                n_complete += sum(len(v) for v in _message_index_counts(fh, c))
        # a plain streaming reader reads them before hitting the cut
        streamed = 0
        with open(cut_path, 'rb') as fh:
            try:
                for record in StreamReader(fh).records:
                    streamed += type(record).__name__ == 'Message'
            except Exception:
                pass
        assert streamed >= n_complete > 0
        got = list(read_messages(cut_path))
        assert n_complete <= len(got) == streamed < len(expected)
        want = [(topic, t, rm.serialize(m)) for topic, t, m in expected][: len(got)]
        assert sorted((g.topic, g.log_time_ns, rm.serialize(g.msg)) for g in got) == \
            sorted(want)
        counts_before_cut.append(len(got))
    assert counts_before_cut[0] < counts_before_cut[1]


def _message_index_counts(fh, chunk_index):
    fh.seek(chunk_index.chunk_start_offset + chunk_index.chunk_length)
    data = fh.read(chunk_index.message_index_length)
    out = []
    records = StreamReader(io.BytesIO(data), skip_magic=True).records
    while True:
        try:
            record = next(records)
        except (StopIteration, EndOfFile):
            return out
        assert isinstance(record, MessageIndex)
        out.append(record.records)


def test_interrupt_inside_with_block_leaves_a_valid_file(tmp_path):
    path = tmp_path / 'int.mcap'
    with pytest.raises(KeyboardInterrupt), McapRecorder(path, CONVENTION_TOPICS) as rec:
        for k in range(50):
            rec.write('/clock', rm.clock(k), k)
        raise KeyboardInterrupt
    assert rec.closed
    rec.close()  # idempotent
    assert summarize(path).topics['/clock'].message_count == 50
    assert len(list(read_ros2_messages(str(path)))) == 50


def test_write_rejects_bad_input_without_writing(tmp_path):
    path = tmp_path / 'bad.mcap'
    rec = McapRecorder(path, {'/clock': (rm.CLOCK, 'sensor_data')})
    rec.write('/clock', rm.clock(10), 10)
    with pytest.raises(ValueError, match='backwards'):
        rec.write('/clock', rm.clock(9), 9)
    with pytest.raises(ValueError, match='rosgraph_msgs/msg/Clock'):
        rec.write('/clock', rm.float64_multiarray([1.0]), 11)
    with pytest.raises(ValueError, match='topic'):
        rec.write('/nope', rm.clock(11), 11)
    with pytest.raises(ValueError, match='log_time_ns'):
        rec.write('/clock', rm.clock(11), -1)
    rec.write('/clock', rm.clock(10), 10)  # equal stamps are allowed
    assert rec.message_counts == {'/clock': 2}
    rec.close()
    with pytest.raises(ValueError, match='closed'):
        rec.write('/clock', rm.clock(12), 12)
    assert [m.log_time_ns for m in read_messages(path)] == [10, 10]


@pytest.mark.parametrize('kwargs, match', [
    ({'topics': {'clock': (rm.CLOCK, 'sensor_data')}}, 'topic'),
    ({'topics': {'/c': ('pkg/msg/Nope', 'sensor_data')}}, 'type'),
    ({'topics': {'/c': (rm.CLOCK, 'fast')}}, 'QoS'),
    ({'topics': {'/c': (rm.CLOCK, 'sensor_data')}, 'compression': 'gzip'}, 'compression'),
    ({'topics': {'/c': (rm.CLOCK, 'sensor_data')}, 'chunk_size': 0}, 'chunk_size'),
])
def test_constructor_validates_before_creating_the_file(tmp_path, kwargs, match):
    path = tmp_path / 'x.mcap'
    with pytest.raises(ValueError, match=match):
        McapRecorder(path, **kwargs)
    assert not path.exists()


@pytest.mark.parametrize('compression', ['lz4', 'none'])
def test_other_compressions_read_back(tmp_path, compression):
    path = tmp_path / f'{compression}.mcap'
    with McapRecorder(path, CONVENTION_TOPICS, compression=compression) as rec:
        for k in range(20):
            rec.write('/effort_controller/commands', rm.float64_multiarray([k, 1.0]), k)
    assert summarize(path).compression == ({''} if compression == 'none' else {'lz4'})
    data = [m.ros_msg.data[0] for m in read_ros2_messages(str(path))]
    assert data == list(range(20))


def test_qos_yaml_is_rosbag2_v9_text():
    text = qos_yaml([QOS_PROFILES['sensor_data']])
    assert text.splitlines()[:4] == ['- history: keep_last', '  depth: 5',
                                     '  reliability: best_effort', '  durability: volatile']
    assert text.endswith('avoid_ros_namespace_conventions: false')


def test_reads_a_bag_recorded_by_another_writer_with_extra_topics(tmp_path):
    """
    A rosbag2 directory from rosbags' own writer (as ros2 bag record makes it).

    It holds a custom message type unknown to the Jazzy store, whose definition must come
    from the file, an ordinary std_msgs/String topic, and joint states in shuffled order.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    custom = 'my_robot_msgs/msg/Temperature'
    custom_def = 'float64 celsius\nstring sensor\n'
    store.register(get_types_from_msg(custom_def, custom))
    bag = tmp_path / 'robot_bag'
    perm = [3, 0, 5, 1, 4, 2]
    q = np.linspace(0.1, 0.6, 6)
    with RosbagsWriter(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        c_js = writer.add_connection('/joint_states', rm.JOINT_STATE, typestore=store)
        c_t = writer.add_connection('/temperature', custom, typestore=store)
        c_s = writer.add_connection('/chatter', 'std_msgs/msg/String', typestore=store)
        for k in range(5):
            js = rm.joint_state(k, [NAMES[i] for i in perm], q[perm] + k, q[perm], q[perm])
            writer.write(c_js, k, store.serialize_cdr(js, rm.JOINT_STATE))
            temp = store.types[custom](celsius=20.0 + k, sensor='arm')
            writer.write(c_t, k, store.serialize_cdr(temp, custom))
            s = store.types['std_msgs/msg/String'](data=f'hi {k}')
            writer.write(c_s, k, store.serialize_cdr(s, 'std_msgs/msg/String'))
    got = list(read_messages(bag))
    assert Counter(g.topic for g in got) == {'/joint_states': 5, '/temperature': 5,
                                             '/chatter': 5}
    temps = [g.msg.celsius for g in got if g.topic == '/temperature']
    assert temps == [20.0, 21.0, 22.0, 23.0, 24.0]
    js = [rm.parse_joint_state(g.msg, NAMES) for g in got if g.topic == '/joint_states']
    np.testing.assert_array_equal(js[2].position, q + 2)
    only = list(read_messages(bag, topics=['/joint_states']))
    assert [g.topic for g in only] == ['/joint_states'] * 5


def test_channels_without_usable_schema_are_skipped(tmp_path):
    path = tmp_path / 'mixed.mcap'
    with open(path, 'wb') as fh:
        w = Writer(fh)
        w.start(profile='ros2', library='test')
        s_ok = w.register_schema(rm.CLOCK, 'ros2msg', rm.msgdef(rm.CLOCK).encode())
        s_bad = w.register_schema('other_pkg/msg/Unknown', 'ros2msg', b'')
        c_ok = w.register_channel('/clock', 'cdr', s_ok)
        c_bad = w.register_channel('/mystery', 'cdr', s_bad)
        c_json = w.register_channel('/json', 'json', 0)
        for k in range(3):
            w.add_message(c_ok, k, rm.serialize(rm.clock(k)), k)
            w.add_message(c_bad, k, b'\x00\x01\x00\x00abcd', k)
            w.add_message(c_json, k, b'{}', k)
        w.finish()
    got = list(read_messages(path))
    assert [(g.topic, rm.parse_clock(g.msg)) for g in got] == [('/clock', k) for k in range(3)]


# --------------------------------------------------------------------------- robust reading

REAL_BAGS = Path(__file__).resolve().parents[1] / '..' / 'shared' / 'testdata' / 'rosbag2'
BAG_ENTRIES = ['only_topics.mcap', 'topics_and_services.mcap', 'talker', 'wbag',
               'multiple_files', 'cdr_test']


def _raw_counts(files):
    """Independent count: Message records per topic, by mcap's plain stream reader."""
    counts = Counter()
    for file in files:
        channels = {}
        with open(file, 'rb') as fh:
            for record in StreamReader(fh).records:
                if type(record).__name__ == 'Channel':
                    channels[record.id] = record.topic
                    counts[record.topic] += 0  # topics without messages are listed too
                elif type(record).__name__ == 'Message':
                    counts[channels[record.channel_id]] += 1
    return counts


@pytest.mark.parametrize('entry', BAG_ENTRIES)
def test_real_rosbag2_bags_are_read_completely(entry):
    """Bags written by rosbag2 itself: every message of every decodable topic, in order."""
    if not REAL_BAGS.is_dir():
        pytest.skip(f'real rosbag2 test bags not found at {REAL_BAGS.resolve()} '
                    '(CI has shared/ beside the clone)')
    path = REAL_BAGS / entry
    files = sorted(path.glob('*.mcap')) if path.is_dir() else [path]
    raw = _raw_counts(files)
    stats = ReadStats()
    got = list(read_messages(path, stats=stats))
    decoded = Counter(m.topic for m in got)
    assert {t: n for t, (_ty, n) in stats.topics.items()} == dict(raw)
    assert dict(decoded) == {t: n for t, n in raw.items()
                             if n and t not in stats.skipped_channels}
    assert sum(decoded.values()) > 0 and not stats.skipped and not stats.truncated
    assert set(stats.skipped_channels) <= {t for t in raw if '_service_event' in t}
    meta = path / 'metadata.yaml' if path.is_dir() else None
    if meta is not None and meta.exists():
        info = YAML(typ='safe').load(meta.read_text())['rosbag2_bagfile_information']
        listed = {e['topic_metadata']['name']: e['message_count']
                  for e in info['topics_with_message_count']}
        assert {t: raw[t] for t in listed} == listed
    for topic in decoded:  # per topic, log times never go back (across split files too)
        times = [m.log_time_ns for m in got if m.topic == topic]
        assert times == sorted(times)


def _js_bytes(k):
    msg = rm.joint_state(1000 + k, ['a', 'b'], np.array([k, -k], float), np.array([1.0, 2.0]),
                         np.array([0.5 * k, 3.0]))
    return msg, rm.serialize_cdr(msg, rm.JOINT_STATE)


def test_a_message_rosbags_refuses_is_decoded_by_mcap_ros2(tmp_path):
    path = tmp_path / 'trailing.mcap'
    topics = {'/a/joint_states': (rm.JOINT_STATE, 'sensor_data'),
              '/b/joint_states': (rm.JOINT_STATE, 'sensor_data')}
    with McapRecorder(path, topics) as rec:
        for k in range(20):
            msg, data = _js_bytes(k)
            rec.write('/a/joint_states', msg, 1000 + k)
            rec.write_serialized('/b/joint_states', data + bytes(8), 1000 + k)
    with pytest.raises(Exception, match='size mismatch'):  # not vacuous: rosbags refuses
        rm.TYPESTORE.deserialize_cdr(_js_bytes(0)[1] + bytes(8), rm.JOINT_STATE)
    stats = ReadStats()
    got = list(read_messages(path, stats=stats))
    assert stats.fallback_decoded == {'/b/joint_states': 20} and not stats.skipped
    a = [m.msg for m in got if m.topic == '/a/joint_states']
    b = [m.msg for m in got if m.topic == '/b/joint_states']
    assert len(a) == len(b) == 20
    for x, y in zip(a, b, strict=True):  # same classes and values as the clean decode
        assert type(x) is type(y) and rm.serialize(x) == rm.serialize(y)


def test_a_message_no_decoder_reads_is_skipped_and_counted(tmp_path):
    path = tmp_path / 'bad_payload.mcap'
    with McapRecorder(path, {'/js': (rm.JOINT_STATE, 'sensor_data')}) as rec:
        for k in range(5):
            data = _js_bytes(k)[1]
            rec.write_serialized('/js', data if k != 2 else data[:10], 1000 + k)
    stats = ReadStats()
    got = list(read_messages(path, stats=stats))
    assert [m.log_time_ns for m in got] == [1000, 1001, 1003, 1004]
    assert stats.skipped == {'/js': 1}


@pytest.mark.parametrize('keep', [0.6, 0.1, 200])
def test_a_truncated_file_yields_a_prefix_with_one_warning(run_file, tmp_path, caplog, keep):
    path, expected = run_file
    raw = path.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(raw[:keep if isinstance(keep, int) else int(keep * len(raw))])
    stats = ReadStats()
    with caplog.at_level(logging.WARNING, logger='inverse_dynamics_learner.recording'):
        got = list(read_messages(cut, stats=stats))
    assert len([r for r in caplog.records if r.levelno >= logging.WARNING]) == 1
    assert stats.truncated == [str(cut)]
    want = [(topic, t, rm.serialize(m)) for topic, t, m in expected][: len(got)]
    assert [(g.topic, g.log_time_ns, rm.serialize(g.msg)) for g in got] == want
    if keep == 200:
        assert got == []
    with pytest.raises(ValueError, match='no readable summary|no summary'):
        summarize(cut)


@pytest.mark.parametrize('content, what', [(b'', 'empty file'), (b'\x00' * 64, 'not an MCAP'),
                                           (b'#ROSBAG V2.0\n' * 4, 'not an MCAP')])
def test_empty_and_non_mcap_files_are_one_line_errors(tmp_path, content, what):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(content)
    for call in (lambda: list(read_messages(bad)), lambda: summarize(bad)):
        with pytest.raises(ValueError, match=what) as info:
            call()
        assert '\n' not in str(info.value) and str(bad) in str(info.value)


def test_a_sqlite_bag_directory_is_named(tmp_path):
    (tmp_path / 'bag').mkdir()
    (tmp_path / 'bag' / 'bag_0.db3').write_bytes(b'SQLite format 3\x00')
    with pytest.raises(ValueError, match=r'bag_0\.db3.*ros2 bag convert'):
        list(read_messages(tmp_path / 'bag'))
