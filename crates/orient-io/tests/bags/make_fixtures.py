#!/usr/bin/env python3
"""Writes the robot-recording fixtures of orient's tests with writers independent of orient:
the `mcap` + `mcap-ros2-support` packages (MCAP, CDR) and `rosbags` (ROS 2 MCAP and sqlite3
bags, ROS 1 bags). The source is the bundled BROAD excerpt (data/broad_excerpt, CC BY 4.0).

    python3 -m venv crates/orient-io/scripts/.venv
    crates/orient-io/scripts/.venv/bin/pip install -r crates/orient-io/scripts/requirements-bags.txt
    crates/orient-io/scripts/.venv/bin/python crates/orient-io/tests/bags/make_fixtures.py [OUT_DIR]

With `--full CSV OUT.mcap` it writes one whole BROAD trial instead, and `--check-output OUT.mcap`
decodes an `orient fuse` MCAP output independently (the opt-in test
`broad_trial_mcap_matches_csv` of orient-cli does both, in a temporary directory).
"""

import csv
import math
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[3]
EXCERPT = ROOT / "data" / "broad_excerpt" / "01_undisturbed_slow_rotation_A_25-85s.csv"

SEP = "=" * 80 + "\n"
HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
TIME = "int32 sec\nuint32 nanosec\n"
VEC3 = "float64 x\nfloat64 y\nfloat64 z\n"
QUAT = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"


def msgdef(top, deps):
    return top + "".join(f"{SEP}MSG: {name}\n{body}" for name, body in deps)


IMU_DEF = msgdef(
    "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
    "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
    "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
    "float64[9] linear_acceleration_covariance\n",
    [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME),
     ("geometry_msgs/Quaternion", QUAT), ("geometry_msgs/Vector3", VEC3)],
)
MAG_DEF = msgdef(
    "std_msgs/Header header\ngeometry_msgs/Vector3 magnetic_field\n"
    "float64[9] magnetic_field_covariance\n",
    [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME),
     ("geometry_msgs/Vector3", VEC3)],
)
TEMP_DEF = msgdef(
    "std_msgs/Header header\nfloat64 temperature\nfloat64 variance\n",
    [("std_msgs/Header", HEADER), ("builtin_interfaces/Time", TIME)],
)
STRING_DEF = "string data\n"


def rows(path, n=None):
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        for i, row in enumerate(r):
            if n is not None and i >= n:
                return
            yield row


def ns(t_s):
    return int(round(float(t_s) * 1e9))


def stamp(t_ns):
    return {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}


def imu_msg(row, t_ns):
    return {
        "header": {"stamp": stamp(t_ns), "frame_id": "imu_link"},
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": [-1.0] + [0.0] * 8,
        "angular_velocity": {a: float(row[f"gyr_{a}"]) for a in "xyz"},
        "angular_velocity_covariance": [0.0] * 9,
        "linear_acceleration": {a: float(row[f"acc_{a}"]) for a in "xyz"},
        "linear_acceleration_covariance": [0.0] * 9,
    }


def mag_msg(row, t_ns):
    # µT in the CSV, tesla in the message.
    return {
        "header": {"stamp": stamp(t_ns), "frame_id": "imu_link"},
        "magnetic_field": {a: float(row[f"mag_{a}"]) * 1e-6 for a in "xyz"},
        "magnetic_field_covariance": [0.0] * 9,
    }


def mcap_ros2(path, csv_path, n=None, mag_every=1, mag_lead_ns=0, extra=None, temp_every=0,
              compression=None):
    """An MCAP by mcap-ros2-support: Imu on /imu/data_raw, MagneticField on /imu/mag every
    `mag_every`-th row (stamped `mag_lead_ns` before that row), optional Temperature."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    comp = {None: CompressionType.NONE, "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4}[compression]
    with open(path, "wb") as f:
        w = Writer(f, compression=comp)
        s_imu = w.register_msgdef("sensor_msgs/msg/Imu", IMU_DEF)
        s_mag = w.register_msgdef("sensor_msgs/msg/MagneticField", MAG_DEF)
        s_tmp = w.register_msgdef("sensor_msgs/msg/Temperature", TEMP_DEF)
        s_str = w.register_msgdef("std_msgs/msg/String", STRING_DEF)
        seq = 0
        for i, row in enumerate(rows(csv_path, n)):
            t = ns(row["t_s"])
            if extra is not None:
                t = extra(i, t)
            w.write_message("/imu/data_raw", s_imu, imu_msg(row, t), log_time=t, sequence=seq)
            if mag_every and i % mag_every == 0 and row["mag_x"] != "":
                tm = t - mag_lead_ns
                w.write_message("/imu/mag", s_mag, mag_msg(row, tm), log_time=tm, sequence=seq)
            if temp_every and i % temp_every == 0:
                m = {"header": {"stamp": stamp(t), "frame_id": "imu_link"},
                     "temperature": 25.0 + i * 0.001, "variance": 0.0}
                w.write_message("/imu/temperature", s_tmp, m, log_time=t, sequence=seq)
            if i == 0:
                w.write_message("/chatter", s_str, {"data": "not an IMU"}, log_time=t)
            seq += 1
        w.finish()


def rosbags_bags(out, n):
    """ROS 2 sqlite3 and ROS 1 bags of the first `n` rows by rosbags (its own CDR and ROS 1
    serializers, its own message definitions)."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    data = list(rows(EXCERPT, n))
    ts2 = get_typestore(Stores.ROS2_HUMBLE)
    ts1 = get_typestore(Stores.ROS1_NOETIC)

    def msgs(ts, ros1):
        T = ts.types
        Header = T["std_msgs/msg/Header"]
        Time = T["builtin_interfaces/msg/Time"]
        V3 = T["geometry_msgs/msg/Vector3"]
        Q = T["geometry_msgs/msg/Quaternion"]
        Imu = T["sensor_msgs/msg/Imu"]
        Mag = T["sensor_msgs/msg/MagneticField"]
        import numpy as np
        z9 = np.zeros(9)
        for i, row in enumerate(data):
            t = ns(row["t_s"])
            st = Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)
            h = Header(seq=i, stamp=st, frame_id="imu_link") if ros1 else \
                Header(stamp=st, frame_id="imu_link")
            imu = Imu(header=h, orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0),
                      orientation_covariance=z9,
                      angular_velocity=V3(**{a: float(row[f"gyr_{a}"]) for a in "xyz"}),
                      angular_velocity_covariance=z9,
                      linear_acceleration=V3(**{a: float(row[f"acc_{a}"]) for a in "xyz"}),
                      linear_acceleration_covariance=z9)
            yield t, "imu", imu
            if i % 2 == 0:
                mag = Mag(header=h,
                          magnetic_field=V3(**{a: float(row[f"mag_{a}"]) * 1e-6 for a in "xyz"}),
                          magnetic_field_covariance=z9)
                yield t, "mag", mag

    names = {"imu": ("/imu/data_raw", "sensor_msgs/msg/Imu"),
             "mag": ("/imu/mag", "sensor_msgs/msg/MagneticField")}
    d2 = out / "broad01_head_db3"
    shutil.rmtree(d2, ignore_errors=True)
    with Writer2(d2, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        conns = {k: w.add_connection(t, ty, typestore=ts2) for k, (t, ty) in names.items()}
        for t, k, m in msgs(ts2, False):
            w.write(conns[k], t, ts2.serialize_cdr(m, names[k][1]))
    shutil.copy(next(d2.glob("*.db3")), out / "broad01_head.db3")
    shutil.rmtree(d2)

    p1 = out / "broad01_head.bag"
    p1.unlink(missing_ok=True)
    w = Writer1(p1)
    w.set_compression(Writer1.CompressionFormat.LZ4)
    with w:
        conns = {k: w.add_connection(t, ts1.types[ty].__msgtype__ if hasattr(ts1.types[ty], "__msgtype__") else ty, typestore=ts1)
                 for k, (t, ty) in names.items()}
        for t, k, m in msgs(ts1, True):
            w.write(conns[k], t, ts1.serialize_ros1(m, names[k][1]))


def check_output(path):
    """Decodes an `orient fuse -o OUT.mcap` file with mcap-ros2-support (its own schema parser
    and CDR decoder) and prints `imu N diag N transform N cov_filled N`."""
    import json

    from mcap.reader import make_reader
    from mcap_ros2.reader import read_ros2_messages

    n = {"/orient/imu": 0, "/orient/diagnostics": 0}
    filled = 0
    with open(path, "rb") as f:
        for m in read_ros2_messages(f, topics=list(n)):
            n[m.channel.topic] += 1
            if m.channel.topic == "/orient/imu":
                r = m.ros_msg
                q = r.orientation
                assert abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1) < 1e-9
                c = r.orientation_covariance
                filled += c[0] > 0 and c[4] > 0 and c[8] > 0
    tf = 0
    with open(path, "rb") as f:
        for _, _, msg in make_reader(f).iter_messages(topics=["/orient/transform"]):
            j = json.loads(msg.data)
            assert j["child_frame_id"] == "imu_link"
            tf += 1
    print(f"imu {n['/orient/imu']} diag {n['/orient/diagnostics']} transform {tf} "
          f"cov_filled {filled}")


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--check-output":
        check_output(Path(sys.argv[2]))
        return
    if len(sys.argv) == 4 and sys.argv[1] == "--full":
        mcap_ros2(Path(sys.argv[3]), Path(sys.argv[2]), compression="zstd")
        return
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE
    out.mkdir(parents=True, exist_ok=True)
    # 1500 rows (5.2 s) with the magnetometer on every row: the same data as the CSV rows.
    mcap_ros2(out / "broad01_head.mcap", EXCERPT, n=1500, compression="zstd")
    # 300 rows, magnetometer on every 4th row stamped 1 ms early, temperature every 10th,
    # lz4 chunks.
    mcap_ros2(out / "lowrate_mag.mcap", EXCERPT, n=300, mag_every=4, mag_lead_ns=1_000_000,
              temp_every=10, compression="lz4")
    # Bad bags: the 60th IMU stamp goes back 1 ms; uncompressed.
    mcap_ros2(out / "nonmonotonic.mcap", EXCERPT, n=100,
              extra=lambda i, t: t - 10_000_000 if i == 59 else t)
    wrong_and_ambiguous(out)
    rosbags_bags(out, 300)


def wrong_and_ambiguous(out):
    """`wrong_type.mcap`: /imu/data_raw carries MagneticField (no Imu topic); `two_imus.mcap`:
    two Imu topics; `bad_payload.mcap`: an Imu schema whose 5th message is cut short."""
    from mcap.writer import CompressionType, Writer as RawWriter
    from mcap_ros2.writer import Writer

    data = list(rows(EXCERPT, 20))
    with open(out / "wrong_type.mcap", "wb") as f:
        w = Writer(f, compression=CompressionType.NONE)
        s = w.register_msgdef("sensor_msgs/msg/MagneticField", MAG_DEF)
        for row in data:
            t = ns(row["t_s"])
            w.write_message("/imu/data_raw", s, mag_msg(row, t), log_time=t)
        w.finish()
    with open(out / "two_imus.mcap", "wb") as f:
        w = Writer(f, compression=CompressionType.NONE)
        s = w.register_msgdef("sensor_msgs/msg/Imu", IMU_DEF)
        for row in data:
            t = ns(row["t_s"])
            w.write_message("/imu/data_raw", s, imu_msg(row, t), log_time=t)
            w.write_message("/imu2/data_raw", s, imu_msg(row, t), log_time=t)
        w.finish()
    # The raw mcap writer with an independently serialized payload, to cut one short.
    from mcap_ros2._dynamic import serialize_dynamic
    enc = serialize_dynamic("sensor_msgs/msg/Imu", IMU_DEF)["sensor_msgs/msg/Imu"]
    with open(out / "bad_payload.mcap", "wb") as f:
        w = RawWriter(f, compression=CompressionType.NONE)
        w.start(profile="ros2", library="make_fixtures.py")
        sid = w.register_schema("sensor_msgs/msg/Imu", "ros2msg", IMU_DEF.encode())
        cid = w.register_channel("/imu/data_raw", "cdr", sid)
        for i, row in enumerate(data):
            t = ns(row["t_s"])
            b = enc(imu_msg(row, t))
            if i == 4:
                b = b[:100]
            w.add_message(cid, log_time=t, data=b, publish_time=t, sequence=i)
        w.finish()


if __name__ == "__main__":
    main()
