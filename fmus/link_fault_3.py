"""FMU: communication-link fault injection on 3 channels (packet loss, Bernoulli or Gilbert-Elliott; delay and jitter; quantization; stuck-at)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.link import LinkFault3

LinkFault3Slave = slave_class(LinkFault3, "link_fault_3")
