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

"""Forward the components' Python ``logging`` warnings to a ROS node's logger (no ROS import)."""

from __future__ import annotations

import logging
from typing import Any


class RosLogHandler(logging.Handler):
    """
    Forward Python ``logging`` records (the components' warnings) to a ROS node's logger.

    ``ros_logger`` is anything with ``debug/info/warning/error/fatal(text)`` methods, e.g.
    ``node.get_logger()``.
    """

    def __init__(self, ros_logger: Any) -> None:
        """Wrap ``ros_logger``."""
        super().__init__()
        self.ros_logger = ros_logger

    def emit(self, record: logging.LogRecord) -> None:
        """
        Send one record at the matching ROS severity.

        Each severity is called from its own line: rclpy identifies a log call by the caller's
        file and line and refuses a different severity from the same place ("Logger severity
        cannot be changed between calls"), so one shared call would raise on the first record
        of another level.
        """
        text = f'{record.name}: {record.getMessage()}'
        if record.levelno >= logging.CRITICAL:
            self.ros_logger.fatal(text)
        elif record.levelno >= logging.ERROR:
            self.ros_logger.error(text)
        elif record.levelno >= logging.WARNING:
            self.ros_logger.warning(text)
        elif record.levelno >= logging.INFO:
            self.ros_logger.info(text)
        else:
            self.ros_logger.debug(text)


def forward_logging(ros_logger: Any, names: tuple[str, ...] = ('inverse_dynamics_learner',
                                                               'sim_node')) -> RosLogHandler:
    """Attach a :class:`RosLogHandler` to the package loggers ``names``; return it."""
    handler = RosLogHandler(ros_logger)
    for name in names:
        logger = logging.getLogger(name)
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)
    return handler
