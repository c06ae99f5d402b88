"""The kernels of an N-channel block written once per channel-part, as C functions of one channel.

A block whose kernels are written per channel (``channel_kernels``, see
:class:`ftc_fmu.faults.channels.FaultBlock`) has each part traced for every channel. The C texts
of the channels then differ only where a channel's own slot, message or index stands: a value
``vr_u_1`` / ``vr_u_2``, a kernel state ``st_latch_1``, a local ``b_u_1``, a message text, the
index of its delay line or generator. Those places become fields of the channel's row in
``ftc_channels`` (``inst->values[ch->u]``), and the part is written once, as
``static int ftc_<part>(ftc_instance *inst, const ftc_channel *ch, ...)``. The text of channel
``i`` with its fields put back is, token for token, the text traced for channel ``i``: the C
performs the same operations on the same slots.
"""

from __future__ import annotations

import re
from typing import Dict, List, Optional, Sequence, Tuple

#: C tokens: string literals, identifiers, numbers, white space, any other character.
_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[A-Za-z_]\w*|\d+(?:\.\d*)?(?:[eE][-+]?\d+)?|\s+|.', re.S)


class ChannelTable:
    """The fields of ``ftc_channel`` (by name: C type and the value of each channel) and the parts."""

    def __init__(self, n_channels: int) -> None:
        self.n_channels = n_channels
        self.fields: Dict[str, Tuple[str, Tuple[str, ...]]] = {}

    def _field(self, fields: Dict[str, Tuple[str, Tuple[str, ...]]], column: Tuple[str, ...],
               before: Sequence[str]) -> Optional[str]:
        """The C expression standing for ``column`` (one token per channel, after the tokens ``before``),
        adding its field."""
        matches = [re.fullmatch(rf"(vr|st|b)_(\w+)_{i}", token) for i, token in enumerate(column, 1)]
        if all(matches) and len({(m.group(1), m.group(2)) for m in matches}) == 1:
            kind, stem = matches[0].group(1), matches[0].group(2)
            if kind == "b":
                return f"b_{stem}"
            name = stem if kind == "vr" else f"state_{stem}"
            known = fields.get(name)
            if known is not None and known[1] != column:
                return None
            fields[name] = ("int", column)
            return f"ch->{name}"
        if all(t.startswith('"') for t in column):
            kind, ctype = "text", "const char *"
        elif all(re.fullmatch(r"\d+", t) for t in column):
            # an index into inst->state.numbers, inst->state.delays, inst->rngs: named after the array
            array = before[-2] if len(before) >= 2 and before[-1] == "[" and before[-2].isidentifier() else "index"
            kind, ctype = array, "int"
        elif all(re.fullmatch(r"\d+(?:\.\d*)?(?:[eE][-+]?\d+)?", t) for t in column):
            kind, ctype = "number", "double"
        else:
            return None
        for name, (known_type, values) in fields.items():
            if known_type == ctype and values == column and name.startswith(kind + "_"):
                return f"ch->{name}"
        name = f"{kind}_{sum(1 for f in fields if f.startswith(kind + '_')) + 1}"
        fields[name] = (ctype, column)
        return f"ch->{name}"

    def template(self, texts: Sequence[str]) -> Optional[str]:
        """One C text for the per-channel ``texts`` (channel 1, 2, ...), or None if they differ otherwise."""
        tokens = [_TOKEN.findall(text) for text in texts]
        if len({len(t) for t in tokens}) != 1:
            return None
        fields = dict(self.fields)
        out: List[str] = []
        constant = set()
        renamed = set()
        for column in zip(*tokens):
            if len(set(column)) == 1:
                out.append(column[0])
                constant.add(column[0])
                continue
            expression = self._field(fields, column, out)
            if expression is None:
                return None
            if expression.startswith("b_"):
                renamed.add(expression)
            out.append(expression)
        if renamed & constant:  # a channel's local would take the name of a shared one
            return None
        self.fields = fields
        return "".join(out)

    def declaration(self) -> List[str]:
        """``ftc_channel`` and the table ``ftc_channels`` of every channel's fields."""
        lines = ["/* the slots, messages and indices of each channel: a channel function reads channel i's",
                 " * through ftc_channels[i - 1] */",
                 "typedef struct {",
                 *(f"    {ctype}{'' if ctype.endswith('*') else ' '}{name};"
                   for name, (ctype, _) in self.fields.items()),
                 "} ftc_channel;", "",
                 f"static const ftc_channel ftc_channels[{self.n_channels}] = {{"]
        for c in range(self.n_channels):
            lines.append(f"    {{   /* channel {c + 1} */")
            lines += [f"        .{name} = {values[c]}," for name, (_, values) in self.fields.items()]
            lines.append("    },")
        return lines + ["};", ""]


def channel_call_loops(loops: Sequence[Sequence[str]], n_channels: int, arguments: Tuple[str, ...]) -> str:
    """The C loops of a kernel that call its channel functions, channel by channel."""
    passed = "".join(f", {a}" for a in arguments)
    lines = []
    for loop in loops:
        lines.append(f"    for (int c = 0; c < {n_channels}; ++c) {{")
        for part in loop:
            lines.append(f"        const int failed_{part} = ftc_{part}(inst, &ftc_channels[c]{passed});")
            lines.append(f"        if (failed_{part}) return failed_{part};")
        lines.append("    }")
    return "\n".join(lines) + "\n"
