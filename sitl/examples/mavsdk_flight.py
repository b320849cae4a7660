"""Fly an fgw-sitl vehicle with MAVSDK-Python 4 (the native binding): connect, telemetry, arm,
take off, goto, offboard position, hold, land. Run it in a venv with ``pip install mavsdk``::

    fgw-sitl configs/asymmetric.yaml --speedup 5 &
    python sitl/examples/mavsdk_flight.py udpout://127.0.0.1:5760

Not part of the package's tests (mavsdk is not a dependency); docs/sitl.md records a run.
"""

import asyncio
import sys
import time

from mavsdk import ComponentType, Configuration
from mavsdk.asyncio.mavsdk import Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync, PositionNedYaw
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

URL = sys.argv[1] if len(sys.argv) > 1 else "udpout://127.0.0.1:5760"


async def first(subscribe, timeout_s: float = 10.0):
    """The first item of a MAVSDK subscription, or TimeoutError."""

    async def get():
        async for item in subscribe():
            return item

    return await asyncio.wait_for(get(), timeout_s)


async def main() -> None:
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as mavsdk:
        await mavsdk.add_any_connection(URL)
        system = await mavsdk.first_autopilot(timeout_s=10.0)
        print("autopilot:", await system.autopilot_type())
        tel, act, off = TelemetryAsync(system), ActionAsync(system), OffboardAsync(system)
        # ArduPilot Copter streams nothing until asked (its SRn_* defaults are 0): ask.
        for setter in ("set_rate_position", "set_rate_home", "set_rate_in_air",
                       "set_rate_landed_state"):
            await getattr(tel, setter)(5.0)
        print("position:", await first(tel.subscribe_position))
        home = await first(tel.subscribe_home)
        print("home:", home)
        print("health:", await first(tel.subscribe_health))
        await act.set_takeoff_altitude(20.0)
        await act.arm()
        await act.takeoff()
        t0 = time.monotonic()
        async for p in tel.subscribe_position():
            if p.relative_altitude_m > 19.0 or time.monotonic() - t0 > 30:
                print("climbed to", p.relative_altitude_m)
                break
        await act.goto_location(home.latitude_deg + 0.0003, home.longitude_deg,
                                home.absolute_altitude_m + 25.0, 0.0)
        t0 = time.monotonic()
        async for p in tel.subscribe_position():
            if abs(p.latitude_deg - home.latitude_deg - 0.0003) * 111e3 < 1.0 or \
                    time.monotonic() - t0 > 30:
                print("goto reached:", p)
                break
        await off.set_position_ned(PositionNedYaw(0.0, 0.0, -25.0, 0.0))
        await off.start()
        for _ in range(40):  # about 20 Hz for 2 s, as offboard expects
            await off.set_position_ned(PositionNedYaw(510.0, 500.0, -25.0, 0.0))
            await asyncio.sleep(0.05)
        print("after offboard:", await first(tel.subscribe_position))
        await off.stop()
        await act.hold()
        print("hold; flight mode:", await first(tel.subscribe_flight_mode))
        await act.land()
        async for armed in tel.subscribe_armed():
            if not armed:
                print("landed and disarmed")
                break


if __name__ == "__main__":
    asyncio.run(main())
