"""What the rollout helper is sent each round (firmware_py.service.rollout_helper.HelperPlanner.begin):
(round id, model, thetas, settings, standing.portable(), lead). portable() drops the fence's index, but
the model (RolloutFactory) caches the controller's FenceIndex once any round ran in-process (the helper
degraded, in backoff, not started yet), and the model is pickled with every request from then on."""
import math
import pickle
import time

from firmware_py.avoidance import RouteFence
from firmware_py.fence import Fence, FenceIndex, PolygonZone
from firmware_py.model.plant import Scenario
from firmware_py.model.rollout import RolloutFactory
from firmware_py.planner import Standing

N = 250
VERTICES = tuple(((500.0 + (30.0 if k % 2 else 0.0)) * math.cos(2 * math.pi * k / N),
                  (500.0 + (30.0 if k % 2 else 0.0)) * math.sin(2 * math.pi * k / N)) for k in range(N))
FENCE = Fence(polygons=(PolygonZone(VERTICES, True),))


def test_the_request_sent_to_the_helper_does_not_carry_the_controllers_fence_index():
    index = FenceIndex(FENCE)
    index.clearance(0.0, 0.0)  # the controller's index, used by its own avoidance
    model = RolloutFactory(Scenario(duration=20.0), -100.0, 100.0)
    standing = Standing(0.0, (300.0, 0.0, 0.0, 0.0, 0.0, 0.0), False, None, None, 20.0, (0.0, 0.0),
                        RouteFence(FENCE, 7.0, index))
    small = len(pickle.dumps((model, standing.portable())))
    model(standing, None)  # a round in the control step (schedule.start when the helper cannot take it)
    t = time.perf_counter()
    request = pickle.dumps((model, standing.portable()))
    spent = time.perf_counter() - t
    assert len(request) < 4 * small + 100_000, (
        f"request grew from {small} B to {len(request)} B ({spent * 1e3:.1f} ms to pickle, in the control step)")
