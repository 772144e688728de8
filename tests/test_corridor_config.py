"""Corridor files: sites inline or by path, shared defaults, the shared nodes' parameters, one-line errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from windsafe_ros.errors import ConfigError
from windsafe_ros.site.config import Site
from windsafe_ros.site.corridor import Corridor, load_config, load_corridor


def write(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def corridor(tmp_path: Path, **overrides) -> Path:
    write(tmp_path / "j3.yaml", {"site": {"station_id": "m8_j3", "road_id": "M8"},
                                 "station": {"source": "sim://?seed=3"}, "risk": {"road_bearing_deg": 80.0}})
    body = {"name": "m8", "deployment": "shared_risk",
            "defaults": {"site": {"road_id": "M8"}, "risk": {"exposure": "embankment", "eta_limit": 0.9},
                         "advisory": {"relax_hold_s": 30.0}},
            "sites": ["j3.yaml",
                      {"site": {"station_id": "m8_j4"}, "station": {"source": "sim://?seed=4"},
                       "risk": {"exposure": "bridge_windward"}}]}
    body.update(overrides)
    return write(tmp_path / "corridor.yaml", {"corridor": body})


def test_sites_by_path_and_inline_share_the_defaults(tmp_path):
    c = load_corridor(corridor(tmp_path))
    assert [s.station_id for s in c.sites] == ["m8_j3", "m8_j4"]
    j3, j4 = c.sites
    assert j3.sections["risk"] == {"exposure": "embankment", "eta_limit": 0.9, "road_bearing_deg": 80.0}
    assert j4.sections["risk"]["exposure"] == "bridge_windward"  # the site's own value wins
    assert j4.road_id == "M8" and j4.sections["advisory"]["relax_hold_s"] == 30.0


def test_shared_parameters_are_per_station(tmp_path):
    params = load_corridor(corridor(tmp_path)).shared_parameters()
    risk = params["/m8/risk"]["ros__parameters"]
    assert risk["stations"] == ["m8_j3", "m8_j4"] and risk["eta_limit"] == 0.9
    assert risk["m8_j3"]["road_bearing_deg"] == 80.0 and risk["m8_j4"]["exposure"] == "bridge_windward"
    assert "eta_limit" not in risk["m8_j3"]
    assert params["/m8/advisory"]["ros__parameters"]["m8_j4"] == {"road_id": "M8", "relax_hold_s": 30.0}


def test_sites_spread_over_the_risk_nodes_the_file_names(tmp_path):
    """risk_nodes: 2 deals the unnamed sites out in file order; a site's own risk_node wins; each node's parameters
    hold its own stations only, the advisory's every station."""
    sites = [{"site": {"station_id": f"s{i}"}, "station": {"source": "sim://"}} for i in range(5)]
    sites[4] = {**sites[4], "risk_node": "west"}
    sites[1] = {"path": str(write(tmp_path / "s1.yaml", sites[1])), "risk_node": "west"}
    c = load_corridor(corridor(tmp_path, risk_nodes=2, sites=sites))
    assert c.risk_node_of == {"s0": "risk_1", "s1": "risk_west", "s2": "risk_2", "s3": "risk_1", "s4": "risk_west"}
    assert c.risk_nodes == ["risk_1", "risk_west", "risk_2"]
    params = c.shared_parameters()
    assert set(params) == {"/m8/risk_1", "/m8/risk_west", "/m8/risk_2", "/m8/advisory"}
    west = params["/m8/risk_west"]["ros__parameters"]
    assert west["stations"] == ["s1", "s4"] and {"s1", "s4"} <= set(west) and "s0" not in west
    assert west["eta_limit"] == 0.9 and west["tick_s"] == 0.1
    assert params["/m8/advisory"]["ros__parameters"]["stations"] == [f"s{i}" for i in range(5)]
    one = load_corridor(corridor(tmp_path))  # the default: one risk node, named as before
    assert one.risk_nodes == ["risk"] and set(one.shared_parameters()) == {"/m8/risk", "/m8/advisory"}


def test_load_config_tells_sites_and_corridors_apart(tmp_path):
    assert isinstance(load_config(corridor(tmp_path)), Corridor)
    assert isinstance(load_config(tmp_path / "j3.yaml"), Site)


@pytest.mark.parametrize(("overrides", "key"), [
    ({"deployment": "shared"}, "corridor.deployment"),
    ({"sites": []}, "corridor.sites"),
    ({"tick_s": 0}, "corridor.tick_s"),
    ({"colour": 1}, "colour"),
    ({"sites": [{"site": {"station_id": "a"}}, {"site": {"station_id": "a"}}]}, "corridor.sites[1]"),
    ({"sites": [{"site": {"station_id": "a"}, "risk": {"eta_limit": 0.8}}, {"site": {"station_id": "b"}}]},
     "risk.eta_limit"),
    ({"sites": [{"site": {"station_id": "a"}, "rsik": {}}]}, "corridor.sites[0]"),
    ({"sites": ["missing.yaml"]}, "missing.yaml"),
    ({"sites": [{"site": {"station_id": "a"}, "network": {}}]}, "corridor.network"),
    ({"defaults": {"site": {"station_id": "x"}}}, "defaults.site.station_id"),
    ({"risk_nodes": 0}, "corridor.risk_nodes"),
    ({"risk_nodes": 2, "deployment": "per_station"}, "corridor.risk_nodes"),
    ({"sites": [{"site": {"station_id": "a"}, "risk_node": "no way"}]}, "corridor.sites[0]"),
    ({"sites": [{"site": {"station_id": "a"}, "risk_node": "w"}], "deployment": "per_station"}, "risk_node"),
])
def test_errors_name_the_key(tmp_path, overrides, key):
    with pytest.raises(ConfigError) as err:
        load_corridor(corridor(tmp_path, **overrides))
    assert key in str(err.value) and "\n" not in str(err.value)


def test_a_bad_corridor_is_one_line_and_status_2(tmp_path):
    path = corridor(tmp_path, deployment="everywhere")
    run = subprocess.run([sys.executable, "-m", "windsafe_ros", "run", "--config", str(path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert len(run.stderr.strip().splitlines()) == 1 and "corridor.deployment" in run.stderr


def test_the_shipped_demo_corridor_loads():
    from importlib import resources

    c = load_corridor(Path(str(resources.files("windsafe_ros") / "data" / "corridors" / "demo.yaml")))
    assert c.deployment == "shared_risk" and len(c.sites) == 3
    assert all(s.instrument_source.startswith("sim://") for s in c.sites)
    assert {s.sections["risk"]["exposure"] for s in c.sites} == {"flat", "bridge_windward", "embankment"}


def test_a_station_view_of_the_parameters_follows_live_values_and_new_ones():
    """StationParams.as_dict: the station's own value over the node's, a live set seen at once, a parameter
    declared later included, and no other station's values."""
    from windsafe_ros.corridor.common import StationParams
    from windsafe_ros.nodes.params import Params

    p = Params({"tick_s": 0.1, "a.friction": 0.5, "b.friction": 0.7, "a.camber": 0.02, "camber": 0.0})
    a = StationParams(p, "a")
    assert a.as_dict() == {"tick_s": 0.1, "camber": 0.02, "friction": 0.5, "station_id": "a"}
    p.__dict__["a.friction"] = 0.3  # a live parameter set
    assert a.as_dict()["friction"] == 0.3 and a.friction == 0.3
    p.__dict__["a.exposure"] = "flat"  # declared after the first call
    assert a.as_dict()["exposure"] == "flat" and StationParams(p, "b").as_dict()["friction"] == 0.7
