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


"""Shared by the tests that need Debian's ROS build tools (colcon, ament linters, catkin_pkg)."""

import os
import shutil

import pytest

REQUIRE_ENV = 'INVDYN_REQUIRE_ROS_TOOLS'


def missing_tool(reason: str) -> None:
    """Skip the test, or fail it when INVDYN_REQUIRE_ROS_TOOLS=1 (as in CI)."""
    if os.environ.get(REQUIRE_ENV) == '1':
        pytest.fail(f'{reason}, but {REQUIRE_ENV}=1 requires it (run tools/ci_ros_checks.sh)')
    pytest.skip(f'{reason} (install it with tools/ci_ros_checks.sh)')


def find_executable(name: str) -> str:
    """Return the path of a Debian or ROS tool, or skip/fail the test when it is absent."""
    # Debian's tool first: the tests run the tools without PYTHONPATH (no venv paths), which
    # suits /usr/bin's but breaks a sourced ROS 2's own copy in /opt/ros/<distro>/bin.
    found = '/usr/bin/' + name if os.access('/usr/bin/' + name, os.X_OK) else shutil.which(name)
    if found is None:
        missing_tool(f'{name} is not installed')
    return found
