"""Which collision pairs are checked and which joints move them, against coal's distances."""

import numpy as np
import pinocchio as pin

from tossopt.checks import moving_joints


def test_exclusions_are_rigid_bodies_and_parent_child_links_only(checker):
    rigid = [e for e in checker.excluded if e.endswith("one rigid body")]
    joined = [e for e in checker.excluded if e.endswith("touching at their joint")]
    assert len(rigid) + len(joined) == len(checker.excluded)
    # Link 7, the palm, two closed fingers and the grasped ball: C(5, 2) pairs on one body; and
    # link 6's shell with its A6 housing sphere.
    assert len(rigid) == 10 + 1
    # A1..A7 parent/child cylinders (link 6's sphere adds link 5–link 6 once more), and link 6's
    # shell and sphere each with the five objects on link 7.
    assert len(joined) == 6 + 1 + 2 * 5
    assert all("iiwa_link_6" in e for e in joined if "wsg" in e or "ball" in e)


def test_joints_left_out_of_a_pair_do_not_change_its_distance(checker, robot):
    """Every joint that :func:`moving_joints` leaves out of a self pair (a twist turning a cylinder
    or a sphere in place) leaves coal's distance of the pair where it was, and a joint it keeps
    moves it somewhere in the range."""
    rng = np.random.default_rng(6)
    geometry, model = checker.geometry, checker.model
    data, geometry_data = model.createData(), pin.GeometryData(geometry)
    lo, hi = robot.limits.position_lower, robot.limits.position_upper

    def distance(q, k):
        pin.updateGeometryPlacements(model, data, geometry, geometry_data, q)
        return pin.computeDistance(geometry, geometry_data, k).min_distance

    left_out = kept = 0
    for k in list(checker.self_groups[0].pairs) + [t.pair for t in checker.tables]:
        pair = geometry.collisionPairs[k]
        first, second = geometry.geometryObjects[pair.first], geometry.geometryObjects[pair.second]
        proximal, distal = sorted((first, second), key=lambda g: g.parentJoint)
        moving = set(moving_joints(model, proximal, distal))
        between = {j for j in range(proximal.parentJoint + 1, distal.parentJoint + 1)}
        for _ in range(3):
            q = rng.uniform(lo, hi)
            for joint in between:
                turned = q.copy()
                turned[joint - 1] = rng.uniform(lo[joint - 1], hi[joint - 1])
                change = abs(distance(turned, k) - distance(q, k))
                if joint in moving:
                    kept += change > 1e-4
                else:  # to coal's own precision (its GJK between two cylinders: microns)
                    left_out += 1
                    assert change < 1e-5, (checker.pair_name(k), joint)
    assert left_out > 20 and kept > 20
