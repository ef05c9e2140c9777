"""OpenCL after fork(): a child forked after an Engine was created would wait forever on
its first OpenCL call (the runtime's threads stay in the parent); clshade raises
DeviceError there instead."""
import os
import sys
import time

import numpy as np
import pytest

import clshade

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork()")


def run_in_child(body, timeout=60.0):
    """body() in a forked child; its exit status (124: still running after `timeout`, killed)."""
    pid = os.fork()
    if pid == 0:
        try:
            code = body()
        except BaseException:
            code = 5
        os._exit(code)
    deadline = time.time() + timeout
    while time.time() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.WEXITSTATUS(status)
        time.sleep(0.1)
    os.kill(pid, 9)
    os.waitpid(pid, 0)
    return 124


def expect_device_error(call):
    def body():
        try:
            call()
        except clshade.DeviceError as e:
            return 0 if "fork" in str(e) else 3
        return 4
    return body


def test_a_forked_child_gets_a_device_error_not_a_hang(engine, gbuffer, scene):
    engine.shade(gbuffer, scene)  # OpenCL in use in this process
    sys.stdout.flush()
    assert run_in_child(expect_device_error(lambda: engine.shade(gbuffer, scene))) == 0
    assert run_in_child(expect_device_error(lambda: clshade.Engine().shade(gbuffer, scene))) == 0
    assert run_in_child(expect_device_error(lambda: clshade.Engine.list_devices())) == 0
    # what needs no OpenCL still works there
    assert run_in_child(lambda: 0 if np.isfinite(np.asarray(clshade.reference_shade(gbuffer, scene))).all() else 3) == 0
    engine.shade(gbuffer, scene)  # and the parent goes on
