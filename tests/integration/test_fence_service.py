"""The fence and rally points on the real service process over loopback UDP: uploaded, downloaded
and cleared by pymavlink, by MAVSDK-Python (its geofence and raw-mission plugins) and by
MAVProxy (its fence and rally modules, driven through pexpect on its console); FENCE_STATUS,
SYS_STATUS's geofence bits, a breach said at once, the switch; kept across a restart, and a
damaged fence file met with no fence, CRITICAL, and no resumed homing."""

from __future__ import annotations

import asyncio
import json
import math
import time

import pytest

from firmware_py.geo import DEFAULT_ORIGIN
from firmware_py.mavlink.dialect import mavlink
from firmware_py.mavlink.units import deg_e7
from helpers_mavlink import MavproxyConsole, Service
from helpers_mission import RALLY, ZONE, download, geo, polygon, square, start_homing, upload

pytestmark = pytest.mark.slow

GEOFENCE_BIT = mavlink.MAV_SYS_STATUS_GEOFENCE


def test_a_fence_is_uploaded_reported_breached_switched_and_kept_across_a_restart(tmp_path):
    s = Service(tmp_path)
    try:
        s.connect_gcs()
        s.gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                    mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        version = s.gcs.wait("AUTOPILOT_VERSION")
        assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
        status = s.gcs.wait("SYS_STATUS")
        assert not status.onboard_control_sensors_present & GEOFENCE_BIT  # no fence yet
        items = polygon(ZONE) + [(mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 12.0, *geo(-60.0, 40.0))]
        assert upload(s.gcs, items) == mavlink.MAV_MISSION_ACCEPTED
        assert download(s.gcs) == [(c, p1, deg_e7(lat), deg_e7(lon)) for c, p1, lat, lon in items]
        rally = [(mavlink.MAV_CMD_NAV_RALLY_POINT, 0.0, *geo(30.0, 30.0))]
        assert upload(s.gcs, rally, RALLY) == mavlink.MAV_MISSION_ACCEPTED
        # the recovery point cannot be moved into a zone
        s.gcs.mav.param_set_send(1, 1, b"FTC_HOME_X", 100.0, mavlink.MAV_PARAM_TYPE_REAL32)
        s.gcs.wait("STATUSTEXT", lambda m: m.text.startswith("FTC_HOME_X=100 rejected"))  # (in 50-character chunks)
        assert s.param("FTC_HOME_X").param_value == 0.0
        # a breach: the estimate inside the zone for longer than FTC_FENCE_DEB (1 s)
        for _ in range(25):
            s.send_odometry(95.0, 0.0, 0.0)
            time.sleep(0.1)
        s.gcs.wait("STATUSTEXT", lambda m: m.severity == mavlink.MAV_SEVERITY_CRITICAL and "FENCE BREACH" in m.text)
        fence_status = s.gcs.wait("FENCE_STATUS", lambda m: m.breach_status == 1, timeout=15.0)
        assert fence_status.breach_count == 1 and fence_status.breach_type == mavlink.FENCE_BREACH_BOUNDARY
        status = s.gcs.wait("SYS_STATUS", timeout=15.0)
        assert status.onboard_control_sensors_present & GEOFENCE_BIT
        assert status.onboard_control_sensors_enabled & GEOFENCE_BIT
        assert not status.onboard_control_sensors_health & GEOFENCE_BIT
        # the switch: MAV_CMD_DO_FENCE_ENABLE 0 is FTC_FENCE_EN 0
        assert s.command(mavlink.MAV_CMD_DO_FENCE_ENABLE, 0).result == mavlink.MAV_RESULT_ACCEPTED
        assert s.param("FTC_FENCE_EN").param_value == 0.0
        assert s.command(mavlink.MAV_CMD_DO_FENCE_ENABLE, 2).result == mavlink.MAV_RESULT_DENIED
        assert s.terminate() == 0
    finally:
        s.close()
    kept = json.loads((tmp_path / "params.fence.plan").read_text())
    assert kept["fileType"] == "Plan" and len(kept["geoFence"]["polygons"]) == 1
    s = Service(tmp_path)
    try:
        s.connect_gcs()
        assert download(s.gcs) == [(c, p1, deg_e7(lat), deg_e7(lon)) for c, p1, lat, lon in items]
        assert len(download(s.gcs, RALLY)) == 1
        s.gcs.mav.mission_clear_all_send(1, 1, mavlink.MAV_MISSION_TYPE_ALL)
        assert s.gcs.wait("MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
        assert download(s.gcs) == [] and download(s.gcs, RALLY) == []
        assert s.terminate() == 0
    finally:
        s.close()


def test_a_damaged_fence_file_starts_with_no_fence_says_so_and_does_not_resume(tmp_path):
    (tmp_path / "params.fence.plan").write_text('{"fileType": "Plan", "geoFence": {"polygons": [{"inclus')
    (tmp_path / "params.state.yaml").write_text("armed: true\n")  # it was homing when it stopped
    s = Service(tmp_path)
    try:
        s.connect_gcs()
        s.gcs.saw("STATUSTEXT", lambda m: m.severity == mavlink.MAV_SEVERITY_CRITICAL and "Fence not loaded" in m.text,
                  timeout=10.0)
        heartbeat = s.gcs.wait("HEARTBEAT")
        assert not heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED  # not resumed
        assert download(s.gcs) == []
        assert s.proc.poll() is None
        assert s.terminate() == 0
    finally:
        s.close()
    assert "params.fence.plan: line 1: not valid JSON" in s.stdout and "NO fence in force" in s.stdout


def test_a_deployment_config_fence_is_in_force_and_a_bad_one_does_not_start(tmp_path):
    plan = {"fileType": "Plan", "version": 1, "geoFence": {"version": 2, "polygons": [
        {"version": 1, "inclusion": False, "polygon": [list(p) for p in ZONE]}], "circles": []},
        "rallyPoints": {"version": 2, "points": []}}
    (tmp_path / "site.plan").write_text(json.dumps(plan))
    s = Service(tmp_path, config="fence: site.plan\n")
    try:
        s.connect_gcs()
        assert len(download(s.gcs)) == 4
        assert s.terminate() == 0
    finally:
        s.close()
    plan["geoFence"]["polygons"][0]["polygon"] = [list(p) for p in square(0.0, 0.0, 10.0)]  # around the recovery point
    (tmp_path / "site.plan").write_text(json.dumps(plan))
    bad = tmp_path / "bad"
    s = Service(bad, config=f"fence: {tmp_path / 'site.plan'}\n")
    try:
        assert s.proc.wait(60) == 2
    finally:
        s.close()
    lines = [line for line in s.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "fence:" in lines[0] and "recovery point" in lines[0], s.stderr


# --- stock clients ------------------------------------------------------------------------

def test_mavsdk_uploads_downloads_and_clears_the_fence_and_rally_points(tmp_path):
    pytest.importorskip("mavsdk", reason="MAVSDK-Python (the test extra's mavsdk) is not installed")
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.geofence import Circle, FenceType, GeofenceAsync, GeofenceData, Point, Polygon
    from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync

    s = Service(tmp_path)
    s.gcs.close()  # MAVSDK listens on the GCS port instead

    async def session():
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(config) as client:
            await client.add_any_connection(f"udpin://127.0.0.1:{s.gcs_port}")
            system = await client.first_autopilot(timeout_s=30.0)
            assert system is not None, "no autopilot"
            fence = GeofenceAsync(system)
            zone = Polygon([Point(lat, lon) for lat, lon in ZONE], FenceType.EXCLUSION)
            circle = Circle(Point(*geo(-60.0, 40.0)), 12.0, FenceType.EXCLUSION)
            await fence.upload_geofence(GeofenceData([zone], [circle]))
            back = await fence.download_geofence()
            assert len(back.polygons) == 1 and len(back.polygons[0].points) == 4
            assert back.polygons[0].fence_type == FenceType.EXCLUSION
            assert back.polygons[0].points[2].latitude_deg == pytest.approx(ZONE[2][0], abs=1e-7)
            assert len(back.circles) == 1 and back.circles[0].radius == pytest.approx(12.0)
            raw = MissionRawAsync(system)
            lat, lon = geo(30.0, 30.0)
            await raw.upload_rally_points([MissionItem(0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                       mavlink.MAV_CMD_NAV_RALLY_POINT, 1, 0, 0.0, 0.0, 0.0, 0.0,
                                                       deg_e7(lat), deg_e7(lon), 0.0, RALLY)])
            points = await raw.download_rallypoints()
            assert [(p.command, p.x, p.y) for p in points] == [(mavlink.MAV_CMD_NAV_RALLY_POINT, deg_e7(lat),
                                                                deg_e7(lon))]
            await fence.clear_geofence()
            back = await fence.download_geofence()
            assert back.polygons == [] and back.circles == []

    try:
        asyncio.run(asyncio.wait_for(session(), 90.0))
        assert s.terminate() == 0
    finally:
        s.close()
    assert "Fence upload refused" not in s.stdout


MAVPROXY_POLYGON = """# return point, then the polygon, then its closing point (MAVProxy's own format)
{rp}
{a}
{b}
{c}
{d}
{a}
"""


def test_mavproxy_loads_lists_and_clears_the_fence_and_rally_points(tmp_path):
    pexpect = pytest.importorskip("pexpect", reason="pexpect (the test extra) is not installed")
    pytest.importorskip("MAVProxy", reason="MAVProxy (the test extra) is not installed")
    # an inclusion fence around the recovery point, 200 m a side, and one rally point in it
    corners = square(0.0, 0.0, 100.0)
    line = "{:.7f} {:.7f}".format
    (tmp_path / "fence.txt").write_text(MAVPROXY_POLYGON.format(rp=line(*geo(0.0, 0.0)),
                                                                **{k: line(*p) for k, p in zip("abcd", corners)}))
    lat, lon = geo(20.0, -20.0)
    (tmp_path / "rally.txt").write_text(f"QGC WPL 110\n0\t0\t3\t5100\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t0\t0\n")
    s = Service(tmp_path)
    s.gcs.close()
    console = MavproxyConsole(pexpect, f"udpin:127.0.0.1:{s.gcs_port}", tmp_path, "link,fence,rally")
    command = console.command
    try:
        console.expect(r"online system 1", timeout=40)
        command("fence load fence.txt", r"Loaded 5 fence items", r"Sent all 5 fence items",
                r"Got MISSION_ACK: TYPE_FENCE: ACCEPTED")
        command("fence list", r"Requesting 4 fence items", r"5001 0 ")
        command("rally load rally.txt", r"Got MISSION_ACK: TYPE_RALLY: ACCEPTED")
        command("rally list", r"Requesting 1 rally items", r"5100 3 ")
        command("fence clear", r"Got MISSION_ACK: TYPE_FENCE: ACCEPTED")
        command("fence list", r"Requesting 0 fence items")
        command("exit")
    finally:
        console.close()
        assert s.terminate() == 0
        s.close()
    kept = json.loads((tmp_path / "params.fence.plan").read_text())
    assert kept["geoFence"]["polygons"] == [] and len(kept["rallyPoints"]["points"]) == 1


#: A wall across the line from (150, 0) m to the recovery point: 50..54 m north, 80 m long.
WALL = [geo(50.0, -40.0), geo(54.0, -40.0), geo(54.0, 40.0), geo(50.0, 40.0)]


def test_a_fence_uploaded_while_homing_gives_a_route_and_its_next_point(tmp_path):
    """pymavlink uploads a wall across the line while the vehicle homes: the controller says the route
    and reports the corner it homes to (POSITION_TARGET_GLOBAL_INT), not the recovery point."""
    s = Service(tmp_path)
    feed = None
    try:
        feed = start_homing(s)
        time.sleep(1.5)
        assert not [m for m in s.gcs.drain(0.0) if m.get_type() == "POSITION_TARGET_GLOBAL_INT"]  # open water
        assert upload(s.gcs, polygon(WALL)) == mavlink.MAV_MISSION_ACCEPTED
        said = s.gcs.wait("STATUSTEXT", lambda m: m.text.startswith("Route to the recovery point"), timeout=10.0)
        assert "2 corner(s)" in said.text and said.severity == mavlink.MAV_SEVERITY_INFO
        text = said.text + s.gcs.wait("STATUSTEXT", lambda m: m.id == said.id and m.chunk_seq == 1).text  # 50 a chunk
        target = s.gcs.wait("POSITION_TARGET_GLOBAL_INT", timeout=5.0)
        lat, lon = target.lat_int / 1e7, target.lon_int / 1e7
        from firmware_py.geo import to_local
        x, y = to_local(lat, lon, DEFAULT_ORIGIN)
        # the wall's near corner moved out by the margin said (the still vehicle's 0.2 m/s through the water
        # reads as a current, which widens it: FTC_OA_CUR_K)
        margin = float(text.split(" m from the fence")[0].rsplit(", ", 1)[1])
        assert margin > 7.0
        assert x == pytest.approx(54.0 + 1.02 * margin, abs=0.1)
        assert abs(y) == pytest.approx(40.0 + 1.02 * margin, abs=0.1)
        assert target.coordinate_frame == mavlink.MAV_FRAME_GLOBAL_INT
    finally:
        if feed is not None:
            feed.close()
        assert s.terminate() == 0
        s.close()


def test_mavproxy_uploads_a_fence_while_the_vehicle_homes_and_the_route_changes(tmp_path):
    pexpect = pytest.importorskip("pexpect", reason="pexpect (the test extra) is not installed")
    pytest.importorskip("MAVProxy", reason="MAVProxy (the test extra) is not installed")
    rows = [f"{k}\t0\t3\t{mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION}\t4\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t0\t1"
            for k, (lat, lon) in enumerate(WALL)]
    (tmp_path / "wall.txt").write_text("QGC WPL 110\n" + "\n".join(rows) + "\n")
    s = Service(tmp_path)
    feed = console = None
    try:
        feed = start_homing(s)
        s.gcs.close()  # MAVProxy is the ground station from here on
        console = MavproxyConsole(pexpect, f"udpin:127.0.0.1:{s.gcs_port}", tmp_path, "link,fence")
        console.expect(r"online system 1", timeout=40)
        console.command("fence load wall.txt", r"Got MISSION_ACK: TYPE_FENCE: ACCEPTED")
        console.expect(r"Route to the recovery point: 2 corner", timeout=15)  # its STATUSTEXT, on MAVProxy's console
        console.command("exit")
    finally:
        if console is not None:
            console.close()
        if feed is not None:
            feed.close()
        assert s.terminate() == 0
        s.close()
    assert "Route to the recovery point: 2 corner(s)" in s.stdout + s.stderr
