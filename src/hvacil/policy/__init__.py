"""A trained policy with numpy alone: its inputs (``features``), its network (``inference``), its file (``file``)."""

from .features import FEATURE_SETS, FEATURE_UNITS, PAPER_FEATURES, InputRows, build_features, feature_names
from .file import POLICY_FORMAT, PolicyFile, check_parameters, network_from_file, read_policy_file
from .inference import OOD_MARGIN, BatchForward, Network

__all__ = ["FEATURE_SETS", "FEATURE_UNITS", "OOD_MARGIN", "PAPER_FEATURES", "POLICY_FORMAT", "BatchForward",
           "InputRows", "Network", "PolicyFile", "build_features", "check_parameters", "feature_names",
           "network_from_file", "read_policy_file"]
