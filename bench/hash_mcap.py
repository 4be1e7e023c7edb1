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


"""
Hash every recorded message of an MCAP log: the check that a speed change changed nothing.

Prints one SHA-256 over all (topic, log_time, data) triples in log order, and one per topic
with its message count.  Compare the output of a run before and after a change::

    invdyn run --duration 12 --quiet --out /tmp/a && python bench/hash_mcap.py /tmp/a/run.mcap
"""

from __future__ import annotations

import argparse
from collections import defaultdict
import hashlib

from mcap.reader import make_reader


def hash_mcap(path: str) -> tuple[str, dict[str, tuple[int, str]]]:
    """Return the overall hex digest and {topic: (count, hex digest)} of one MCAP file."""
    total = hashlib.sha256()
    per: dict[str, hashlib._Hash] = defaultdict(hashlib.sha256)
    counts: dict[str, int] = defaultdict(int)
    with open(path, 'rb') as f:
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            for h in (total, per[channel.topic]):
                h.update(channel.topic.encode())
                h.update(message.log_time.to_bytes(8, 'little'))
                h.update(len(message.data).to_bytes(8, 'little'))
                h.update(message.data)
            counts[channel.topic] += 1
    return total.hexdigest(), {t: (counts[t], per[t].hexdigest()) for t in sorted(per)}


def main() -> None:
    """Print the hashes of the files given."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('paths', nargs='+', help='MCAP files')
    args = ap.parse_args()
    for path in args.paths:
        digest, per = hash_mcap(path)
        print(f'{path}: {digest}')
        for topic, (count, h) in per.items():
            print(f'  {topic:32} {count:7d} {h[:16]}')


if __name__ == '__main__':
    main()
