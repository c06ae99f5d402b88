"""FMU: communication-link fault injection on 2 channels (packet loss, Bernoulli or Gilbert-Elliott; delay and jitter; quantization; stuck-at)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.link import LinkFault2

LinkFault2Slave = slave_class(LinkFault2, "link_fault_2")
