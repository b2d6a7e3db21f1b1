#!/usr/bin/env python3
"""Publish the highway-env overtaking trace as the CARLA bridge's ROS 2 topics through
Cyclone DDS (PyPI `cyclonedds`), a DDS implementation independent of tscx's.

    python3 cyclonedds_publisher.py ../fixtures/highway_overtake_20hz.csv [speed]

The types follow ROS 2's DDS conventions (`pkg::msg::dds_::Type_`, topics under `rt/`);
the other car is actor 7; ego's indicators go out as carla.VehicleLightState bits on
/carla/ego_vehicle/light_state. Discovery stays on loopback (CYCLONEDDS_URI below).
"""

import csv
import os
import sys
import time
from dataclasses import dataclass, field

import loopback  # noqa: E402,F401  (sets CYCLONEDDS_URI before cyclonedds loads)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = "map"


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point32(IdlStruct, typename="geometry_msgs::msg::dds_::Point32_"):
    x: float32 = 0.0
    y: float32 = 0.0
    z: float32 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Accel(IdlStruct, typename="geometry_msgs::msg::dds_::Accel_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class Polygon(IdlStruct, typename="geometry_msgs::msg::dds_::Polygon_"):
    points: sequence[Point32] = field(default_factory=list)


@dataclass
class SolidPrimitive(IdlStruct, typename="shape_msgs::msg::dds_::SolidPrimitive_"):
    type: uint8 = 1
    dimensions: sequence[float64, 3] = field(default_factory=lambda: [4.5, 1.8, 1.5])
    polygon: Polygon = field(default_factory=Polygon)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = "ego_vehicle"
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class Object(IdlStruct, typename="derived_object_msgs::msg::dds_::Object_"):
    header: Header = field(default_factory=Header)
    id: uint32 = 0
    detection_level: uint8 = 1
    object_classified: bool = True
    pose: Pose = field(default_factory=Pose)
    twist: Twist = field(default_factory=Twist)
    accel: Accel = field(default_factory=Accel)
    polygon: Polygon = field(default_factory=Polygon)
    shape: SolidPrimitive = field(default_factory=SolidPrimitive)
    classification: uint8 = 6
    classification_certainty: uint8 = 255
    classification_age: uint32 = 0


@dataclass
class ObjectArray(IdlStruct, typename="derived_object_msgs::msg::dds_::ObjectArray_"):
    header: Header = field(default_factory=Header)
    objects: sequence[Object] = field(default_factory=list)


@dataclass
class UInt32(IdlStruct, typename="std_msgs::msg::dds_::UInt32_"):
    data: uint32 = 0


def main(csv_path, speed=10.0):
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=1_000_000_000), Policy.History.KeepLast(1000))
    writers = {
        name: DataWriter(dp, Topic(dp, "rt" + name, ty, qos=qos), qos=qos)
        for name, ty in [
            ("/carla/ego_vehicle/odometry", Odometry),
            ("/carla/ego_vehicle/objects", ObjectArray),
            ("/carla/ego_vehicle/light_state", UInt32),
        ]
    }
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and not all(w.get_matched_subscriptions() for w in writers.values()):
        time.sleep(0.05)
    if not all(w.get_matched_subscriptions() for w in writers.values()):
        sys.exit("no subscriber matched within 20 s")
    time.sleep(0.5)
    start = time.monotonic()
    for i, r in enumerate(rows):
        t = float(r["t"])
        due = start + t / speed
        if due > time.monotonic():
            time.sleep(due - time.monotonic())
        ns = round(t * 1e9)
        header = Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000))
        odo = Odometry(header=header)
        odo.pose.pose.position = Point(x=float(r["ego_x"]), y=float(r["ego_y"]))
        odo.twist.twist.linear = Vector3(x=float(r["ego_v"]))
        other = Object(header=header, id=7, classification_age=i)
        other.pose.position = Point(x=float(r["other_x"]), y=float(r["other_y"]))
        other.twist.linear = Vector3(x=float(r["other_v"]))
        bits = (0x20 if r["ego_ind_left"] == "1" else 0) | (0x10 if r["ego_ind_right"] == "1" else 0)
        writers["/carla/ego_vehicle/odometry"].write(odo)
        writers["/carla/ego_vehicle/objects"].write(ObjectArray(header=header, objects=[other]))
        writers["/carla/ego_vehicle/light_state"].write(UInt32(data=bits))
    time.sleep(1.0)
    print(f"published {len(rows)} frames through Cyclone DDS", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 10.0)
