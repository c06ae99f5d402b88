"""FMU: communication-link fault injection on 1 channel (packet loss, Bernoulli or Gilbert-Elliott; delay and jitter; quantization; stuck-at)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.link import LinkFault1

LinkFault1Slave = slave_class(LinkFault1, "link_fault_1")
