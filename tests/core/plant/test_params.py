import pytest

from core.plant import UnitAddressError, draw_unit, draw_units, nominal_unit, resolve_unit


def test_nominal_edges_and_limp_home_match_spec():
    u = nominal_unit()
    assert u.b_u_v == pytest.approx(1.05, rel=1e-6)
    assert u.b_l_v == pytest.approx(-1.20, rel=1e-6)
    assert u.limp_home_deg == 17.5
    assert u.adc_lsb_v == pytest.approx(20.0 / 4096)


def test_draw_units_is_reproducible_and_index_stable():
    a = draw_units(5, seed=7)
    b = draw_units(3, seed=7)
    assert a[:3] == b
    assert draw_unit(7, 4) == a[4]
    assert draw_units(5, seed=8) != a
    assert a[2].serial == "spread:7:2"


def test_spread_stays_within_spec_bounds():
    nom = nominal_unit()
    for u in draw_units(200, seed=1):
        assert abs(u.limp_home_deg - nom.limp_home_deg) <= 1.5
        assert 0.85 <= u.b_u_v / nom.b_u_v <= 1.15
        assert 0.85 <= u.b_l_v / nom.b_l_v <= 1.15
        assert 0.0 <= u.overlap_deg <= 0.8
        r = u.static_friction_below_nm / nom.static_friction_below_nm
        assert 0.5 <= r <= 1.5


def test_resolve_unit_addresses():
    assert resolve_unit("nominal") == nominal_unit()
    assert resolve_unit("spread:3:2") == draw_unit(3, 2)
    for bad in ("nom", "spread:3", "spread:a:1", "spread:1:-1", ""):
        with pytest.raises(UnitAddressError, match="unknown unit"):
            resolve_unit(bad)


def test_bad_parameters_are_refused_with_the_name():
    with pytest.raises(ValueError, match="inertia_kgm2"):
        nominal_unit().with_changes(inertia_kgm2=0.0)
    with pytest.raises(ValueError, match="limp_home_deg"):
        nominal_unit().with_changes(limp_home_deg=95.0)


def test_resistance_rises_with_temperature():
    u = nominal_unit()
    assert u.resistance_at(120.0) / u.resistance_at(20.0) == pytest.approx(1.39)
    assert u.resistance_at(-40.0) / u.resistance_at(20.0) == pytest.approx(1 - 0.234)
