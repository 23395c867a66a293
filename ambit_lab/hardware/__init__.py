"""Hardware: sealed command files, the pre-execution gate, encoder logs (parquet, CSV, MCAP),
the supported-robot simulation and the analysis of Sec. V-F."""

from ambit_lab.hardware.analysis import (
    AnalysisCfg,
    HardwareAnalysis,
    analyze,
    feedforward_effect,
    results_table,
)
from ambit_lab.hardware.command_file import (
    CommandFile,
    CommandHeader,
    RampCfg,
    SealReport,
    build_command_file,
    command_file_from_run,
    load_command_file,
    make_command_file,
    save_command_file,
    verify_seal,
)
from ambit_lab.hardware.exceptions import (
    CommandFileError,
    GateRefusedError,
    HardwareError,
    LogImportError,
    LogSchemaError,
    SealError,
)
from ambit_lab.hardware.feet_frame import FeetFixedKinematics
from ambit_lab.hardware.gate import (
    CHECKS,
    GateCfg,
    GateFailure,
    GateReport,
    gate_command,
    gate_file,
)
from ambit_lab.hardware.importers import import_csv, import_mcap, read_mcap, write_csv, write_mcap
from ambit_lab.hardware.inverse_dynamics import ContactCfg, PlannedTorques, planned_joint_torques
from ambit_lab.hardware.log_schema import EncoderLog, LogHeader, column_names, read_log, write_log
from ambit_lab.hardware.mcap_layouts import McapImport
from ambit_lab.hardware.mismatch import MismatchDraw, RobotMismatch
from ambit_lab.hardware.supported_sim import SupportedRobot, SupportedSimCfg, simulate_supported

__all__ = [
    "CHECKS",
    "AnalysisCfg",
    "CommandFile",
    "CommandFileError",
    "CommandHeader",
    "ContactCfg",
    "EncoderLog",
    "FeetFixedKinematics",
    "GateCfg",
    "GateFailure",
    "GateRefusedError",
    "GateReport",
    "HardwareAnalysis",
    "HardwareError",
    "LogHeader",
    "LogImportError",
    "LogSchemaError",
    "McapImport",
    "MismatchDraw",
    "PlannedTorques",
    "RampCfg",
    "RobotMismatch",
    "SealError",
    "SealReport",
    "SupportedRobot",
    "SupportedSimCfg",
    "analyze",
    "build_command_file",
    "column_names",
    "command_file_from_run",
    "feedforward_effect",
    "gate_command",
    "gate_file",
    "import_csv",
    "import_mcap",
    "load_command_file",
    "make_command_file",
    "planned_joint_torques",
    "read_log",
    "read_mcap",
    "results_table",
    "save_command_file",
    "simulate_supported",
    "verify_seal",
    "write_csv",
    "write_log",
    "write_mcap",
]
