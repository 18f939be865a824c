"""reports.vehicle writes each study's run with that study's report module, imported
only when such a run is written."""

import subprocess
import sys

import pytest

from wingbeat.reports import vehicle
from wingbeat.studies.control_sweep import ControlSweepRun
from wingbeat.studies.crank_drive import CrankDriveRun
from wingbeat.studies.differential_lock import DifferentialLockRun
from wingbeat.studies.mfi_thorax import MFIThoraxRun
from wingbeat.studies.tec_vehicle import TECRun
from wingbeat.studies.vehicle_run import VehicleRun


@pytest.mark.parametrize(
    ("run", "module"),
    [
        (CrankDriveRun, "crank_drive"),
        (DifferentialLockRun, "differential_lock"),
        (ControlSweepRun, "control_sweep"),
        (TECRun, "tec_vehicle"),
        (MFIThoraxRun, "mfi_thorax"),
    ],
)
def test_each_run_goes_to_its_report(run, module):
    report = vehicle._report(run.__new__(run))
    assert report.__name__ == f"wingbeat.reports.{module}"
    assert all(callable(getattr(report, f)) for f in ("summary", "datasets", "figures"))


def test_a_vehicle_run_is_written_here_and_other_reports_load_lazily():
    assert vehicle._report(VehicleRun.__new__(VehicleRun)) is None
    code = (
        "import sys, wingbeat.reports.vehicle; "
        "print(sorted(m for m in sys.modules if m.startswith('wingbeat.studies.')))"
    )
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout  # fmt: skip
    assert "wingbeat.studies.vehicle_run" in loaded
    for study in ("control_sweep", "differential_lock", "mfi_thorax", "tec_vehicle"):
        assert f"wingbeat.studies.{study}'" not in loaded, study
