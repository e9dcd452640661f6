"""How fast this host runs plain Python right now: the CPU seconds of 10**7 additions.

The project's machines are shared virtual machines whose speed changes over a session (the same
``make test`` took 1.6x the CPU an hour apart); a timing written down beside this figure can be
compared with another taken at another time.  ``python3 benchmarks/host_speed.py``
"""

import os
import time


def python_adds(n: int = 10**7) -> float:
    """CPU seconds of ``n`` additions in a Python loop."""
    start = time.process_time()
    total = 0
    for i in range(n):
        total += i
    return time.process_time() - start


if __name__ == "__main__":
    load = os.getloadavg()[0]
    print(f"10^7 Python additions: {python_adds():.2f} s of CPU (load {load:.2f})")
