"""Type stubs of the compiled extension ``orient._orient`` (the public API is ``orient``)."""

from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

F64 = npt.NDArray[np.float64]

class OrientError(ValueError):
    """Bad input data, or a log or calibration file that cannot be read."""

    file: Optional[str]
    line: Optional[int]
    column: Optional[str]

class Calibration:
    """A calibration file (TOML, schema version 1) and the sensor model it describes."""

    @staticmethod
    def load(path: str) -> "Calibration": ...
    @staticmethod
    def from_toml(text: str, name: str = "<string>") -> "Calibration": ...
    def to_toml(self) -> str: ...
    def save(self, path: str) -> None: ...
    @property
    def path(self) -> str: ...
    @property
    def raw_units(self) -> Dict[str, Optional[str]]: ...
    def apply(
        self,
        gyr: F64,
        acc: F64,
        mag: Optional[F64] = None,
        temp_c: Optional[F64] = None,
    ) -> Tuple[F64, F64, Optional[F64]]: ...

class Filter:
    def __new__(
        cls,
        name: str,
        frame: str = "ned",
        use_mag: bool = True,
        rate_hz: Optional[float] = None,
        settings: Optional[Dict[str, Any]] = None,
    ) -> "Filter": ...
    def update(
        self,
        gyr: Any,
        acc: Any,
        mag: Optional[Any] = None,
        dt: Optional[float] = None,
        t_s: Optional[float] = None,
    ) -> None: ...
    def update_batch(
        self,
        gyr: F64,
        acc: F64,
        mag: Optional[F64] = None,
        dt: Optional[float] = None,
        t_s: Optional[F64] = None,
    ) -> Any: ...
    def reset(self) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def frame(self) -> str: ...
    @property
    def t_s(self) -> Optional[float]: ...
    @property
    def quat(self) -> F64: ...
    @property
    def euler_deg(self) -> F64: ...
    @property
    def sigma_deg(self) -> Optional[F64]: ...
    @property
    def bias(self) -> Optional[F64]: ...
    @property
    def lin_acc(self) -> F64: ...
    @property
    def flags(self) -> Dict[str, bool]: ...

def fuse(
    gyr: F64,
    acc: F64,
    mag: Optional[F64],
    t_s: Optional[F64],
    rate_hz: Optional[float],
    filter: str,
    frame: str,
    smooth: bool,
    use_mag: bool,
    cal: Optional[Calibration],
    settings: Optional[Dict[str, Any]],
    temp_c: Optional[F64],
) -> Dict[str, Any]: ...
def fuse_log(
    path: str,
    filter: str,
    frame: str,
    ref_frame: Optional[str],
    smooth: bool,
    use_mag: bool,
    aid: bool,
    cal: Optional[str],
    settings: Optional[Dict[str, Any]],
    units: Optional[str],
    columns: Optional[str],
    rate_hz: Optional[float],
) -> Dict[str, Any]: ...
def read_log(
    path: str,
    units: Optional[str],
    columns: Optional[str],
    rate_hz: Optional[float],
    cal: Optional[str],
) -> Dict[str, Any]: ...
def decode_packets(data: bytes) -> Tuple[List[Dict[str, Any]], Dict[str, int]]: ...
def mag_delay(
    t_s: F64, gyr: F64, mag: F64, max_delay_ms: float, horizon_ms: float
) -> Dict[str, Any]: ...
def filters() -> List[str]: ...
def errors_deg(quat: F64, ref_quat: F64, frame: str, ref_frame: str) -> F64: ...
