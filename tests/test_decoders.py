"""The decoder interface: built-ins, module:factory, registered plugins, and the docs' example decoder."""


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import ideal_led_events

from evlc_sim import EvlcError, Sequence
from evlc_sim.pipeline.decoders import BUILTIN, Decoder, Detections, TimeMapPlugin, load_decoder, registered_decoders
from evlc_sim.pipeline.scoring import GroundTruth, run_decoder, score_detections
from evlc_sim.sim.protocol import ProtocolConfig, Transmitter, word_duration_us


def test_builtins_and_module_factory_load_as_decoders():
    for name in BUILTIN:
        dec = load_decoder(name)
        assert isinstance(dec, Decoder) and dec.name == name
    dec = load_decoder("mine=stress_decoders:ExampleDecoder")
    assert dec.name == "mine" and isinstance(dec, Decoder)


@pytest.mark.parametrize("spec, msg", [
    ("nosuch", "unknown decoder"), ("no_such_module_x:f", "cannot import"),
    ("stress_decoders:Nope", "has no attribute"), ("numpy:zeros_like", "calling the factory failed"),
    ("collections:OrderedDict", "no reset or decode"),
])
def test_bad_specs_say_what_is_wrong(spec, msg):
    with pytest.raises(EvlcError, match=msg):
        load_decoder(spec)


def test_registered_plugin_is_found_through_its_entry_point(tmp_path, monkeypatch):
    dist = tmp_path / "evlc_demo_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: evlc-demo-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[evlc_sim.decoders]\ndemo-example = stress_decoders:ExampleDecoder\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "demo-example" in registered_decoders()
    dec = load_decoder("demo-example")
    assert type(dec).__name__ == "ExampleDecoder" and dec.name == "demo-example"


def test_detections_validate_their_columns():
    with pytest.raises(EvlcError, match="one entry each"):
        Detections([1, 2], [0], [0], [5])
    d = Detections.concat([Detections([1], [2], [3], [4], confidence=[0.5]), Detections([5], [6], [7], [8],
                                                                                          confidence=[1.0])])
    assert d.t_us.tolist() == [1, 5] and d.confidence.tolist() == [0.5, 1.0] and d.symbols is None


@settings(max_examples=25, deadline=None)
@given(num_bits=st.integers(8, 24), data=st.data(), phase=st.floats(0, 20_000),
       gate=st.sampled_from(["paper", "prophesee"]), cut=st.integers(1, 50))
def test_plugin_decodes_any_id_in_any_chunking_with_its_symbols(num_bits, data, phase, gate, cut):
    led = data.draw(st.integers(0, (1 << num_bits) - 1))
    proto = ProtocolConfig(200, num_bits)
    tx = Transmitter(led, 0, phase_us=phase)
    t, lev = tx.edges(proto, 0, phase + 3 * word_duration_us(led, proto) + 1000)
    ev = ideal_led_events(t, lev)
    dec = TimeMapPlugin(gate)
    dec.reset((1280, 720), proto)
    chunks = np.array_split(ev, min(cut, len(ev)))
    det = Detections.concat([dec.decode(c) for c in chunks])
    assert set(det.led_id.tolist()) == {led} and len(det) >= 1
    # the symbols follow the transmitted ones: after the first start, bits LSB first
    s = det.symbols.symbol.tolist()
    first = s.index(2)
    bits = s[first + 1:first + 1 + num_bits]
    assert sum(b << i for i, b in enumerate(bits)) == led
    ex = load_decoder("stress_decoders:ExampleDecoder")
    ex.reset((1280, 720), proto)
    ref = Detections.concat([ex.decode(c) for c in chunks])
    if gate == "prophesee":
        assert ref.t_us.tolist() == det.t_us.tolist() and ref.led_id.tolist() == det.led_id.tolist()


def test_example_decoder_scores_like_the_builtin_prophesee_gate(wall_sequence):
    with Sequence.open(wall_sequence) as seq:
        gt = GroundTruth(seq)
        a, _ = run_decoder(seq, load_decoder("stress_decoders:ExampleDecoder"), gt.protocol)
        b, _ = run_decoder(seq, load_decoder("timemap-prophesee"), gt.protocol)
    sa, sb = score_detections(gt, a)["summary"], score_detections(gt, b)["summary"]
    assert np.array_equal(a.t_us, b.t_us) and np.array_equal(a.led_id, b.led_id)
    assert sa["word_rate"] == sb["word_rate"] == 1.0


def test_docs_example_is_the_tested_one():
    import inspect
    from pathlib import Path

    import stress_decoders

    doc = (Path(__file__).parent.parent / "docs" / "decoders.md").read_text()
    assert inspect.getsource(stress_decoders.ExampleDecoder) in doc
