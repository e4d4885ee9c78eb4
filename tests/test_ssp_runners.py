"""The system descriptions build.py writes run as they stand in other masters: fmpy's SSP runner and
libcosim (SSP and OSP), trimmed at 100 ft and 25.34 ft/s, every unconnected input given a value; those of the
pythonfmu pair (fmus/) and those of the native pair (fmus/native/, FMUs any FMI 2.0 host loads)."""

import io
import zipfile
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description

import build
from fmu_common.thesis import SAMPLE_PERIOD as H, TRIM_SPEED_FTPS
from fmu_common.units import FT
from orchestrator.connections import Endpoint
from orchestrator.system_description import SSD_NS, SSV_NS, ssp_archive

STOP = 300.0  # s


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def descriptions(request, fmu_dir, tmp_path_factory):
    """build.py's system descriptions: of the pythonfmu pair, and of the native pair beside its FMUs."""
    if request.param == "native":
        plant, controller = request.getfixturevalue("native_plant_fmu"), request.getfixturevalue("native_fmu")
        out = plant.parent
    else:
        plant, controller = fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu"
        out = tmp_path_factory.mktemp("systems")
    osp, ssp = build.write_system_descriptions(plant, controller, out)
    with zipfile.ZipFile(ssp) as z:   # the pair it describes is the one inside
        assert z.read(f"resources/{plant.name}") == plant.read_bytes()
    return osp, ssp


def _libcosim(config_dir, kind: str, steps: int):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = (CosimExecution.from_ssp_file if kind == "ssp" else CosimExecution.from_osp_config_file)(str(config_dir))
    assert ex is not None and ex.num_slaves() == 2
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    assert ex.step(steps)
    plant = ex.slave_index_from_instance_name("plant")
    refs = {(v.name.decode() if isinstance(v.name, bytes) else v.name): v.reference
            for v in ex.slave_variables(plant)}
    return {n: observer.last_real_values(plant, [refs[n]])[0] for n in ("depth", "speed", "stern_plane")}


def test_every_unconnected_input_is_bound_and_none_is_a_connector(descriptions):
    """fmpy's runner overwrites declared input connectors every step; bindings give the values instead."""
    _, ssp = descriptions
    root = ET.fromstring(zipfile.ZipFile(ssp).read("SystemStructure.ssd"))
    ns = {"ssd": SSD_NS, "ssv": SSV_NS}
    ends = {(c.get("endElement"), c.get("endConnector")) for c in root.iter(f"{{{SSD_NS}}}Connection")}
    for comp in root.iter(f"{{{SSD_NS}}}Component"):
        role = comp.get("name")
        md = read_model_description(io.BytesIO(zipfile.ZipFile(ssp).read(comp.get("source"))))
        inputs = {v.name for v in md.modelVariables if v.causality == "input"}
        declared = {c.get("name") for c in comp.iterfind("ssd:Connectors/ssd:Connector", ns)
                    if c.get("kind") == "input"}
        bound = {p.get("name") for p in comp.iterfind(".//ssv:Parameter", ns)}
        unconnected = {n for n in inputs if (role, n) not in ends}
        assert unconnected, role
        assert declared == inputs - unconnected, role
        assert unconnected <= bound, role


def test_fmpy_ssp_runner_runs_the_default_system(descriptions):
    from fmpy.ssp.simulation import simulate_ssp

    _, ssp = descriptions
    result = simulate_ssp(str(ssp), stop_time=STOP, step_size=H)
    assert len(result) == int(STOP / H)
    depth, speed = result["plant.depth"] / FT, result["plant.speed"] / FT
    # fmpy gives every connection 0.0 before the first exchange (the controller sees depth 0 once): a
    # one-sample kick of the planes, then the trim holds
    assert abs(depth[-1] - 100.0) < 1.0 and np.max(np.abs(depth - 100.0)) < 1.0
    assert abs(speed[-1] - TRIM_SPEED_FTPS) < 0.2
    assert np.max(np.abs(result["plant.stern_plane"])) <= np.radians(36.0) + 1e-9


@pytest.mark.parametrize("kind", ["ssp", "osp"])
def test_libcosim_runs_the_default_system(descriptions, tmp_path, kind):
    osp, ssp = descriptions
    if kind == "ssp":
        zipfile.ZipFile(ssp).extractall(tmp_path)
        where = tmp_path
    else:
        where = osp.parent
    end = _libcosim(where, kind, int(STOP / H))
    assert abs(end["depth"] / FT - 100.0) < 0.1
    assert abs(end["speed"] / FT - TRIM_SPEED_FTPS) < 0.1


def test_libcosim_applies_the_ssp_bindings(fmu_dir, tmp_path):
    """A binding that differs from the FMU's start value (ordered depth 130 ft) really reaches the FMU."""
    ssp = ssp_archive(fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu", H, tmp_path / "a.ssp",
                      values={Endpoint("controller", "ordered_depth"): 130.0 * FT})
    zipfile.ZipFile(ssp).extractall(tmp_path / "a")
    end = _libcosim(tmp_path / "a", "ssp", int(STOP / H))
    assert end["depth"] / FT > 120.0
