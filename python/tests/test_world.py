"""A World built through the API: definitions, ids, the particle arrays (views and copies) and
their units."""
import gc
import pathlib

import numpy as np
import pytest

import sphfsi

RHO, G = 1000.0, 9.81


def test_definitions_take_keywords_and_check_them():
    b = sphfsi.BodyDef(shape="sphere", radius=0.02, density=500, position=(0.1, 0.2, 0.3))
    assert b.shape == "sphere" and b.radius == 0.02 and b.position.tolist() == [0.1, 0.2, 0.3]
    with pytest.raises(sphfsi.InputError, match=r"BodyDef has no field 'desnity' \(did you mean 'density'\?\)"):
        sphfsi.BodyDef(desnity=500)
    with pytest.raises(sphfsi.InputError, match="BodyDef.shape must be one of box, sphere"):
        b.shape = "cube"
    with pytest.raises(sphfsi.InputError, match=r"BodyDef.position must be 3 numbers"):
        b.position = (1, 2)
    # Vectors read as read-only copies: changing one in place is an error, not a silent no-op.
    with pytest.raises(ValueError, match="read-only"):
        b.position[0] = 1.0
    # Nested definitions are references: this sets the WorldDef's own field.
    wd = sphfsi.WorldDef()
    wd.solver.dx = 0.01
    wd.solver.domain.periodic = (False, True, False)
    assert wd.solver.dx == 0.01 and wd.solver.domain.periodic == (False, True, False)
    assert sphfsi.WallDef(approach=1).approach == "projection"
    assert "density=500.0" in repr(sphfsi.BodyDef(density=500))


def test_world_input_errors_are_input_errors():
    # The C++ messages, which name the C++ fields.
    with pytest.raises(sphfsi.InputError, match=r"^WorldDef::fluid\.c0 must be > 0"):
        sphfsi.World(sphfsi.WorldDef())
    wd = sphfsi.WorldDef(fluid=sphfsi.FluidParams(c0=10.0))
    with pytest.raises(sphfsi.InputError, match=r"^WorldDef::solver\.dx must be > 0, got 0$"):
        sphfsi.World(wd)


def test_particle_views_shapes_dtypes_and_lifetime(tank):
    w = tank()
    w.add_body(name="box", half_extents=(0.01, 0.015, 0.01), density=500, position=(0.05, 0.015, 0.1),
               linear_factor=(1, 0, 1), angular_factor=(0, 1, 0))
    for _ in range(5):
        w.step()
    p = w.particles()
    n = w.fluid_count + w.marker_count
    assert len(p) == n
    for a, shape, dtype in [(p.position, (n, 3), np.float64), (p.velocity, (n, 3), np.float64),
                            (p.pressure, (n,), np.float64), (p.density, (n,), np.float64),
                            (p.mass, (n,), np.float64), (p.kind, (n,), np.uint8),
                            (p.group, (n,), np.int16), (p.id, (n,), np.uint32)]:
        assert a.shape == shape and a.dtype == dtype and not a.flags.writeable
        assert a.base is w  # a view into the World's memory, which it keeps alive
    with pytest.raises(ValueError, match="read-only"):
        p.pressure[0] = 1.0
    fluid = p.kind == sphfsi.KIND_FLUID
    assert np.count_nonzero(fluid) == w.fluid_count
    assert np.count_nonzero(p.kind == sphfsi.KIND_BODY) == w.body_marker_count("box")
    assert np.all(p.group[fluid] == -1) and np.all(p.group[~fluid] >= 0)
    # The fluid-only arrays are copies of the same values, in the same order.
    assert np.array_equal(w.fluid_positions(), p.position[fluid])
    assert np.array_equal(w.fluid_velocities(), p.velocity[fluid])
    assert np.array_equal(w.fluid_pressures(), p.pressure[fluid])
    assert np.array_equal(w.fluid_densities(), p.density[fluid])
    assert np.array_equal(w.fluid_ids(), p.id[fluid])
    assert w.fluid_positions().flags.writeable and w.fluid_positions().base is None
    copy = np.array(p.position)
    del w
    gc.collect()
    assert np.array_equal(p.position, copy)  # the view kept the World alive


def test_hydrostatic_pressure_is_rho_g_depth(tank):
    depth, width = 0.05, 0.06
    w = tank(depth=depth, width=width)
    probe = w.add_probe(name="mid", type="point", position=(0.03, 0.015, 0.025))
    # Weak compressibility leaves the column ringing by a few % for a while: the pressure is
    # averaged over 20 snapshots in 0.2 s.
    ratios, probe_ratios = [], []
    for k in range(1, 21):
        w.advance_to(0.01 * k)
        x, p = w.fluid_positions(), w.fluid_pressures()
        inner = (x[:, 0] > 0.015) & (x[:, 0] < width - 0.015)  # m, away from the side walls
        row = []
        for z in (0.01, 0.025):
            slab = inner & (np.abs(x[:, 2] - z) < 0.003)
            row.append(p[slab].mean() / (RHO * G * (depth - x[slab, 2]).mean()))  # Pa / Pa
        ratios.append(row)
        probe_ratios.append(w.read_probe(probe)["pressure"] / (RHO * G * 0.025))
    assert np.mean(ratios, axis=0) == pytest.approx([1.0, 1.0], abs=0.04)
    assert np.mean(probe_ratios) == pytest.approx(1.0, abs=0.04)
    assert x[:, 0].min() > 0 and x[:, 0].max() < width and x[:, 2].min() > 0 and x[:, 2].max() < depth + 0.005
    assert np.all(np.abs(w.fluid_densities() / RHO - 1) < 0.01)  # kg/m^3, weakly compressible
    assert np.abs(w.fluid_velocities()).max() < 0.05            # m/s, at rest
    reading = w.read_probe(probe)
    assert set(reading) == {"pressure", "vx", "vy", "vz"}
    assert w.read_probe("mid") == reading
    # No fluid in the tank's walls; a point 3 mm under its floor is 3 mm deep in them.
    solids = w.fluid_in_solids()
    assert solids["checked"] == w.fluid_count and solids["entered"] == 0 and solids["through"] == 0
    assert solids["deepest"] == 0.0
    depth, name = w.solid_depth((0.03, 0.015, -0.003))
    assert depth == pytest.approx(0.003) and name is not None
    assert w.solid_depth((0.03, 0.015, 0.025))[0] < 0 and w.solid_depth((0.03, 0.015, 0.025))[1] is None


def test_body_state_and_fluid_force_units(tank):
    w = tank()
    b = w.add_body(name="box", half_extents=(0.01, 0.015, 0.01), density=500, position=(0.05, 0.015, 0.09),
                   linear_factor=(1, 0, 1), angular_factor=(0, 1, 0))
    w.advance_to(0.01)
    s = w.body_state(b)
    assert s.position.shape == (3,) and s.orientation.shape == (4,) and s.velocity.shape == (3,)
    assert np.linalg.norm(s.orientation) == pytest.approx(1.0)
    # Submerged 1 cm of a 2 cm box: buoyancy about rho g V_submerged up, N.
    F = w.fluid_force(b)
    assert F.shape == (3,) and w.fluid_torque(b).shape == (3,)
    assert F[2] == pytest.approx(RHO * G * 0.02 * 0.03 * 0.01, rel=0.5)
    assert w.time == pytest.approx(0.01, rel=1e-12) and w.steps > 0  # the last steps land on t
    with pytest.raises(sphfsi.InputError, match="advance_to"):
        w.advance_to(float("nan"))
    with pytest.raises(sphfsi.InputError, match="track_force"):
        w.wall_force("tank")


def test_ids_of_another_world_are_refused(tank):
    a, b = tank(), tank()
    ida = a.add_body(half_extents=(0.01, 0.015, 0.01), density=500, position=(0.05, 0.015, 0.09))
    with pytest.raises(sphfsi.InputError):
        b.body_state(ida)
    assert ida == a.bodies[0] and hash(ida) == hash(a.bodies[0]) and not sphfsi.BodyId()


def test_a_blow_up_is_a_state_error(tank):
    w = tank()
    w.add_body(half_extents=(0.01, 0.015, 0.01), density=500, position=(0.05, 0.015, 0.09),
               velocity=(0, 0, -100.0))
    with pytest.raises(sphfsi.StateError, match="step"):
        for _ in range(2000):
            w.step()


def test_add_takes_a_definition_keywords_or_both(tank):
    w = tank()
    box = sphfsi.BodyDef(half_extents=(0.01, 0.015, 0.01), density=500, position=(0.03, 0.015, 0.09))
    a = w.add_body(box, name="a")
    b = w.add_body(box, name="b", position=(0.07, 0.015, 0.09))
    assert w.name(a) == "a" and w.name(b) == "b" and box.name == "body"  # the definition is not changed
    assert w.body_state("b").position.tolist() == [0.07, 0.015, 0.09]
    with pytest.raises(sphfsi.InputError, match="expected a BodyDef"):
        w.add_body(sphfsi.WallDef())
    with pytest.raises(sphfsi.InputError, match="WallDef has no field 'lenght'"):
        w.add_wall(type="plane", lenght=3)


def test_a_mesh_body_is_placed_by_its_file_frame(tank):
    cube = str(pathlib.Path(__file__).resolve().parents[2] / "meshes" / "cube.obj")
    w = tank()
    m = sphfsi.MeshDef(file=cube, scale=0.2, position=(0.05, 0.015, 0.09))  # a 2 cm cube
    b = w.add_body(shape="convex_hull", density=500, mesh=m, linear_factor=(1, 0, 1))
    assert w.body_marker_count(b) > 0
    with pytest.raises(sphfsi.InputError, match="a mesh is for shape 'mesh' or 'convex_hull'"):
        w.add_body(shape="box", mesh=m)
    with pytest.raises(sphfsi.InputError, match="missing.obj"):
        w.add_body(shape="mesh", mesh=sphfsi.MeshDef(file="missing.obj"))
