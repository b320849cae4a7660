"""Fly an fgw-sitl vehicle with the classic MAVSDK-Python API (``pip install mavsdk-grpc``,
``System().connect()`` with its bundled ``mavsdk_server``)::

    fgw-sitl configs/asymmetric.yaml --speedup 5 &
    python sitl/examples/mavsdk_grpc_flight.py udpout://127.0.0.1:5760

Not part of the package's tests (mavsdk-grpc is not a dependency); docs/sitl.md records a run.
"""

import asyncio
import sys
import time

from mavsdk_grpc import System
from mavsdk_grpc.offboard import PositionNedYaw

URL = sys.argv[1] if len(sys.argv) > 1 else "udpout://127.0.0.1:5760"


async def first(stream, timeout_s: float = 15.0):
    """The first item of a MAVSDK stream, or TimeoutError."""

    async def get():
        async for item in stream:
            return item

    return await asyncio.wait_for(get(), timeout_s)


async def main() -> None:
    drone = System()
    await drone.connect(system_address=URL)
    async for state in drone.core.connection_state():
        if state.is_connected:
            print("connected")
            break
    # ArduPilot Copter streams nothing until asked; HOME_POSITION too is sent on request.
    await drone.telemetry.set_rate_position(5.0)
    await drone.telemetry.set_rate_home(1.0)
    print("position:", await first(drone.telemetry.position()))
    home = await first(drone.telemetry.home())
    print("home:", home)
    print("health:", await first(drone.telemetry.health()))
    await drone.action.set_takeoff_altitude(20.0)
    await drone.action.arm()
    await drone.action.takeoff()
    t0 = time.monotonic()
    async for p in drone.telemetry.position():
        if p.relative_altitude_m > 19 or time.monotonic() - t0 > 30:
            print("climbed to", p.relative_altitude_m)
            break
    await drone.action.goto_location(home.latitude_deg + 0.0003, home.longitude_deg,
                                     home.absolute_altitude_m + 25, 0)
    t0 = time.monotonic()
    async for p in drone.telemetry.position():
        if abs(p.latitude_deg - home.latitude_deg - 0.0003) * 111e3 < 1 or \
                time.monotonic() - t0 > 30:
            print("goto reached:", p)
            break
    await drone.offboard.set_position_ned(PositionNedYaw(510.0, 500.0, -25.0, 0.0))
    await drone.offboard.start()
    for _ in range(40):  # about 20 Hz for 2 s
        await drone.offboard.set_position_ned(PositionNedYaw(510.0, 500.0, -25.0, 0.0))
        await asyncio.sleep(0.05)
    print("after offboard:", await first(drone.telemetry.position()))
    await drone.offboard.stop()
    await drone.action.hold()
    print("hold; flight mode:", await first(drone.telemetry.flight_mode()))
    await drone.action.land()
    async for armed in drone.telemetry.armed():
        if not armed:
            print("landed and disarmed")
            break


if __name__ == "__main__":
    asyncio.run(main())
