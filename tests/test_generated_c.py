"""The generated C of the N-channel fault blocks scales with the channels, not with their copies.

Issue 24 asks that ``actuator_fault_4``'s ``model.c`` be at most twice ``actuator_fault_1``'s and
that no generated function reach 1,500 lines. The lines are counted here from the generated text
itself (a function runs from its definition at column 0 to its closing ``}`` at column 0).
That the channel functions compute the same numbers as the Python blocks is the business of
``test_native_fmus.py`` / ``test_native_faults.py`` (native against Python, bit for bit).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Dict

import pytest

from ftc_fmu.backends.native.build import write_sources
from ftc_fmu.backends.native.channels_c import ChannelTable

_DEFINITION = re.compile(r"^(?:static )?int (\w+)\(ftc_instance \*inst")


def function_lengths(source: str) -> Dict[str, int]:
    """``{function name: lines from its definition to its closing brace}`` of a model.c."""
    lengths, name, start = {}, None, 0
    for number, line in enumerate(source.splitlines(), 1):
        match = _DEFINITION.match(line)
        if match and name is None:
            name, start = match.group(1), number
        elif line == "}" and name is not None:
            lengths[name] = number - start + 1
            name = None
    return lengths


@pytest.fixture(scope="module")
def model_sources(tmp_path_factory) -> Dict[str, str]:
    folder = tmp_path_factory.mktemp("generated_c")
    return {name: (write_sources(name, folder / name) / "model.c").read_text()
            for name in ("actuator_fault_1", "actuator_fault_4", "sensor_fault_1", "sensor_fault_4")}


@pytest.mark.parametrize("kind", ["actuator", "sensor"])
def test_four_channels_at_most_twice_one(model_sources, kind):
    one = len(model_sources[f"{kind}_fault_1"].splitlines())
    four = len(model_sources[f"{kind}_fault_4"].splitlines())
    assert four <= 2 * one, f"{kind}_fault_4's model.c has {four} lines, more than twice {kind}_fault_1's {one}"


@pytest.mark.parametrize("name", ["actuator_fault_1", "actuator_fault_4", "sensor_fault_1", "sensor_fault_4"])
def test_largest_function_under_1500_lines(model_sources, name):
    lengths = function_lengths(model_sources[name])
    assert {"ftc_model_check", "ftc_model_init", "ftc_model_outputs", "ftc_model_advance"} <= set(lengths)
    largest = max(lengths, key=lengths.get)
    assert lengths[largest] < 1500, f"{name}: {largest} has {lengths[largest]} lines"


def test_function_lengths_count_a_hand_written_file():
    source = "int a(ftc_instance *inst)\n{\n    return 0;\n}\n\nstatic int b(ftc_instance *inst, double t)\n{\n}\n"
    assert function_lengths(source) == {"a": 4, "b": 3}


def test_channel_template_names_each_channel_slot():
    texts = [f'int f(ftc_instance *inst)\n{{\n    const double b_u_{i} = inst->values[vr_u_{i}];\n'
             f'    inst->states[st_latch_{i}] = b_u_{i} * 2.0;\n'
             f'    ftc_delay_push(&inst->state.delays[{i - 1}], b_u_{i});\n'
             f'    ftc_message_text(inst, "channel {i}: bad");\n}}\n' for i in (1, 2, 3)]
    table = ChannelTable(3)
    assert table.template(texts) == ('int f(ftc_instance *inst)\n{\n    const double b_u = inst->values[ch->u];\n'
                                     '    inst->states[ch->state_latch] = b_u * 2.0;\n'
                                     '    ftc_delay_push(&inst->state.delays[ch->delays_1], b_u);\n'
                                     '    ftc_message_text(inst, ch->text_1);\n}\n')
    assert table.fields == {"u": ("int", ("vr_u_1", "vr_u_2", "vr_u_3")),
                            "state_latch": ("int", ("st_latch_1", "st_latch_2", "st_latch_3")),
                            "delays_1": ("int", ("0", "1", "2")),
                            "text_1": ("const char *", ('"channel 1: bad"', '"channel 2: bad"', '"channel 3: bad"'))}


def test_channel_template_refuses_texts_that_differ_in_their_operations():
    texts = ["x = inst->values[vr_u_1] + 1.0;", "x = inst->values[vr_u_2] * 1.0;"]
    table = ChannelTable(2)
    assert table.template(texts) is None
    assert table.fields == {}
