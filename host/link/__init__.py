"""The link: one request/response exchange with a module over any smbus2-compatible bus.

Exchange (protocol-v1.md section 3), as done here:

1. write the request frame in one I2C write message (its own ``i2c_rdwr``);
2. wait the command's ready time on the clock (50 us, 5 ms for SET_IMU_CONFIG);
3. read ``max(response_size + 3, 4)`` bytes in one read message (an error
   response is 4 bytes, longer than a data-less success);
4. validate. A frame the checksum or the framing rejects is **re-read**, never
   re-sent: the module keeps its answer until the next request, and resending
   would execute the command twice. BUSY is re-read after a short pause. A
   module that reports BAD_CHECKSUM or BAD_LENGTH received a corrupted
   request, which changed no state, so that request is re-sent (bounded). So
   is one answered by an error frame for *another* CODE (the request's CODE
   byte was hit), once a second read of it has shown the module really holds it.

Version (protocol-v2.md section 2): a module speaks version 1 (popcount CHK) or 2
(CRC-8 over the address byte and the frame), fixed by its build. The rules find out
by discovery: the first exchanges with a module whose version is unknown are version
1 IDENTIFYs (the call itself when it is IDENTIFY, as ``ModuleDriver.start`` makes it),
until two answers agree (only the popcount guards them), and their ``protocol`` field
decides how every later frame is built and checked (``host.link.discovery``). The
version is remembered across the module's reboots (its build did not change). When
every try of a request comes back BAD_CHECKSUM, the version may be wrong (a
corrupted discovery answer, a swapped module): the rules discover again and, if the
version changed, send the request once more in the new framing. So do re-reads used
up: a module's answers in the other version fail the check every time.

Confirm read (``host.link.confirm``): a version 2 answer with pairs of bits the CRC
cannot see (``host.link.crc_blind``: GET_ENCODERS, GET_PROXIMITY, GET_AMBIENT) is taken
only once a second read of its first bytes agrees.

Write and read are separate ``i2c_rdwr`` calls so the host waits the ready
time itself; that works at 100 and 400 kHz alike, where a combined write+read
would get BUSY at 400 kHz (protocol-v1.md section 7).

The rules are written once, without I/O (the h11 way): ``LinkRules`` (``host.link.rules``),
a state machine that asks for I/O actions (``host.link.actions``) within the retry budgets
of one ``LinkLimits`` (``host.link.limits``). Two thin drivers do that I/O:
``ProtocolClient`` (``host.link.blocking``: a blocking bus and a clock) and
``AsyncProtocolClient`` (``host.link.aio``: the ready-time waits are ``await
asyncio.sleep``), both ``LinkDriver``s (``host.link.driver``). ``client.ask(name, fields)``
returns the command's answer as a record named by the protocol (``protocol.answers``:
``answer.timestamp_ms``); ``client.call(name, **fields)`` returns it as a dict.
This package is where users import them from, with the link's errors and counters.

Errors: ``NoAcknowledge`` (the address was not acknowledged: module absent,
unpowered or booting), ``ModuleError`` (an error response that reached the
caller, with its code), ``RetriesExhausted`` (re-reads, BUSY retries or resends
used up). All are ``LinkError``. ``LinkStats`` counts every retry and error.
"""

from host.errors import LinkError as LinkError
from host.errors import ModuleError as ModuleError
from host.errors import NoAcknowledge as NoAcknowledge
from host.errors import RetriesExhausted as RetriesExhausted
from host.errors import UnsupportedVersion as UnsupportedVersion
from host.errors import error_label as error_label
from host.link.actions import DONE as DONE
from host.link.actions import READ as READ
from host.link.actions import SLEEP as SLEEP
from host.link.actions import WRITE as WRITE
from host.link.actions import Action as Action
from host.link.actions import Bus as Bus
from host.link.actions import Exchange as Exchange
from host.link.actions import Rules as Rules
from host.link.blocking import ProtocolClient as ProtocolClient
from host.link.driver import LinkDriver as LinkDriver
from host.link.limits import DEFAULT_LIMITS as DEFAULT_LIMITS
from host.link.limits import LinkLimits as LinkLimits
from host.link.messages import MessageCache as MessageCache
from host.link.rules import ERROR_RESPONSE_LEN as ERROR_RESPONSE_LEN
from host.link.rules import LinkRules as LinkRules
from host.link.stats import LinkStats as LinkStats
