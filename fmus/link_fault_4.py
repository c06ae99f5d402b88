"""FMU: communication-link fault injection on 4 channels (packet loss, Bernoulli or Gilbert-Elliott; delay and jitter; quantization; stuck-at)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.link import LinkFault4

LinkFault4Slave = slave_class(LinkFault4, "link_fault_4")
