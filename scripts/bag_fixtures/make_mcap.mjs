// Writes the MCAP fixtures of tests/bag with the MCAP project's own TypeScript writer (@mcap/core)
// and Foxglove's ROS serializers (@foxglove/rosmsg2-serialization for CDR,
// @foxglove/rosmsg-serialization for ROS 1), with the content formulas of make_ros1.py.
//
//   (cd scripts/bag_fixtures && npm install)   # scripts/install_deps.sh does this, into this folder
//   node scripts/bag_fixtures/make_mcap.mjs OUT_DIR
//
// mcap_ros2_zstd.mcap       ros2 profile, zstd chunks of 2 KiB, full summary and indexes
// mcap_ros2_lz4.mcap        lz4 chunks, full summary
// mcap_ros2_unchunked.mcap  messages outside chunks, summary with statistics
// mcap_ros2_nosummary.mcap  uncompressed chunks, no summary, no indexes (linear scan)
// mcap_ros1.mcap            ros1 profile (ros1msg schemas, ros1 encoding), lz4 chunks
// Every file: /scan on two channels (even and odd k), and a /empty channel without messages.
import { McapWriter } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageWriter as Ros2Writer } from "@foxglove/rosmsg2-serialization";
import { MessageWriter as Ros1Writer } from "@foxglove/rosmsg-serialization";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "lz4js";
import { open } from "node:fs/promises";

const SEP = "\n================================================================================\nMSG: ";
const stampDef = (ros2) => (ros2 ? "builtin_interfaces/Time" : "time");
const headerDefs = (ros2) =>
  ros2
    ? SEP + "std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id" + SEP + "builtin_interfaces/Time\nint32 sec\nuint32 nanosec"
    : SEP + "std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id";
const geo = SEP + "geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z" + SEP + "geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w";
const defs = (ros2) => ({
  "sensor_msgs/LaserScan":
    "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities" + headerDefs(ros2),
  "sensor_msgs/PointCloud2":
    "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\nbool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense" +
    SEP + "sensor_msgs/PointField\nstring name\nuint32 offset\nuint8 datatype\nuint32 count" + headerDefs(ros2),
  "nav_msgs/Odometry":
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist" +
    SEP + "geometry_msgs/PoseWithCovariance\ngeometry_msgs/Pose pose\nfloat64[36] covariance" + SEP + "geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation" +
    SEP + "geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z" + SEP + "geometry_msgs/TwistWithCovariance\ngeometry_msgs/Twist twist\nfloat64[36] covariance" +
    SEP + "geometry_msgs/Twist\ngeometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular" + geo + headerDefs(ros2),
  "tf2_msgs/TFMessage":
    "geometry_msgs/TransformStamped[] transforms" + SEP + "geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform" +
    SEP + "geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation" + geo + headerDefs(ros2),
  "sensor_msgs/Imu":
    "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance" + geo + headerDefs(ros2),
  "velodyne_msgs/VelodyneScan":
    "std_msgs/Header header\nVelodynePacket[] packets" + SEP + "velodyne_msgs/VelodynePacket\n" + stampDef(ros2) + " stamp\nuint8[1206] data" + headerDefs(ros2),
  "std_msgs/String": "string data",
});

const ns = (s) => BigInt(Math.round(s * 1e9));
const time = (ros2, s) => {
  const n = ns(s);
  const sec = Number(n / 1000000000n), frac = Number(n % 1000000000n);
  return ros2 ? { sec, nanosec: frac } : { sec, nsec: frac };
};
const header = (ros2, s, frame) => ({ seq: 0, stamp: time(ros2, s), frame_id: frame });
const quat = (yaw) => ({ x: 0, y: 0, z: Math.sin(yaw / 2), w: Math.cos(yaw / 2) });
const tfs = (ros2, s, parent, child, x, y, z, yaw) => ({ header: header(ros2, s, parent), child_frame_id: child, transform: { translation: { x, y, z }, rotation: quat(yaw) } });

function cloudData(k) {
  const big = k === 3;
  if (k % 2 === 0) {
    const b = new DataView(new ArrayBuffer(60));
    for (let i = 0; i < 4; i++) {
      b.setFloat32(15 * i, i + k, !big); b.setFloat32(15 * i + 4, -i, !big); b.setFloat32(15 * i + 8, 0.5 * i, !big);
      b.setUint16(15 * i + 12, i, !big); b.setUint8(15 * i + 14, 10 * i);
    }
    return { height: 1, width: 4, step: 15, big, data: new Uint8Array(b.buffer),
      fields: [["x", 0, 7], ["y", 4, 7], ["z", 8, 7], ["ring", 12, 4], ["intensity", 14, 2]] };
  }
  const b = new DataView(new ArrayBuffer(144));
  for (let r = 0; r < 2; r++) for (let c = 0; c < 3; c++) {
    const i = 3 * r + c, nan = (r + c) % 3 === 0;
    b.setFloat64(24 * i, nan ? NaN : i + k, !big); b.setFloat64(24 * i + 8, nan ? NaN : -i, !big); b.setFloat64(24 * i + 16, nan ? NaN : 0.5 * i, !big);
  }
  return { height: 2, width: 3, step: 24, big, data: new Uint8Array(b.buffer), fields: [["x", 0, 8], ["y", 8, 8], ["z", 16, 8]] };
}

function messages(ros2) {
  const out = [];
  for (let k = 0; k < 10; k++) {
    const ranges = Array.from({ length: 5 + k }, (_, i) => k + i / 4);
    out.push(["/scan", k % 2, "sensor_msgs/LaserScan", 100 + k / 10 + 0.001, {
      header: header(ros2, 100 + k / 10, "abcdefg".slice(0, k % 8)), angle_min: -1, angle_max: 1, angle_increment: 0.5,
      time_increment: 0.001, scan_time: 0.1, range_min: 0.05, range_max: 30, ranges: new Float32Array(ranges),
      intensities: new Float32Array(k % 2 ? [] : ranges.map((r) => 2 * r)) }]);
  }
  for (let k = 0; k < 4; k++) {
    const c = cloudData(k);
    out.push(["/cloud", 0, "sensor_msgs/PointCloud2", 100.05 + k / 10 + 0.001, {
      header: header(ros2, 100.05 + k / 10, "lidar"), height: c.height, width: c.width,
      fields: c.fields.map(([name, offset, datatype]) => ({ name, offset, datatype, count: 1 })),
      is_bigendian: c.big, point_step: c.step, row_step: c.step * c.width, data: c.data, is_dense: false }]);
  }
  for (let k = 0; k < 5; k++) {
    out.push(["/odom", 0, "nav_msgs/Odometry", 100 + k / 4, {
      header: header(ros2, 100 + k / 4, "odom"), child_frame_id: "base_link",
      pose: { pose: { position: { x: k, y: 2 * k, z: 0 }, orientation: quat(0.1 * k) }, covariance: Array.from({ length: 36 }, (_, i) => i) },
      twist: { twist: { linear: { x: 0.5, y: 0, z: 0 }, angular: { x: 0, y: 0, z: 0 } }, covariance: new Array(36).fill(0) } }]);
    out.push(["/tf", 0, "tf2_msgs/TFMessage", 100 + k / 4, { transforms: [
      tfs(ros2, 100 + k / 4, "odom", "base_link", k, 2 * k, 0, 0.1 * k), tfs(ros2, 100 + k / 4, "base_link", "laser", 0.1, 0, 0.2, 0)] }]);
  }
  for (let k = 0; k < 3; k++)
    out.push(["/imu", 0, "sensor_msgs/Imu", 100 + k, {
      header: header(ros2, 100 + k, "imu"), orientation: { x: 0, y: 0, z: 0, w: 1 }, orientation_covariance: new Array(9).fill(0),
      angular_velocity: { x: 0, y: 0, z: k }, angular_velocity_covariance: new Array(9).fill(0),
      linear_acceleration: { x: 0, y: 0, z: 0 }, linear_acceleration_covariance: new Array(9).fill(0) }]);
  for (let k = 0; k < 2; k++)
    out.push(["/velodyne", 0, "velodyne_msgs/VelodyneScan", 100 + k / 10, {
      header: header(ros2, 100 + k / 10, "velodyne"),
      packets: [0, 1, 2].map((p) => ({ stamp: time(ros2, 100 + k / 10 + p / 1000), data: Uint8Array.from({ length: 1206 }, (_, j) => (j + p) % 256) })) }]);
  return out.sort((a, b) => a[3] - b[3]);
}

class FileWritable {
  constructor(handle) { this.handle = handle; this.pos = 0n; }
  position() { return this.pos; }
  async write(buf) { await this.handle.write(buf); this.pos += BigInt(buf.byteLength); }
}

async function write(path, { ros2, compression, chunks = true, summary = true }) {
  const handle = await open(path, "w");
  const writer = new McapWriter({
    writable: new FileWritable(handle), useChunks: chunks, chunkSize: 2048,
    useStatistics: summary, useSummaryOffsets: summary, useChunkIndex: summary, useMessageIndex: summary,
    useAttachmentIndex: summary, useMetadataIndex: summary, repeatSchemas: summary, repeatChannels: summary,
    compressChunk: compression === "zstd" ? (d) => ({ compression: "zstd", compressedData: zstd.compress(d, 3) })
      : compression === "lz4" ? (d) => ({ compression: "lz4", compressedData: lz4.compress(d) }) : undefined,
  });
  await writer.start({ profile: ros2 ? "ros2" : "ros1", library: "lidarloc make_mcap.mjs" });
  const d = defs(ros2);
  const schemas = {}, writers = {}, channels = {};
  for (const [type, text] of Object.entries(d)) {
    const name = ros2 ? type.replace("/", "/msg/") : type;
    schemas[type] = await writer.registerSchema({ name, encoding: ros2 ? "ros2msg" : "ros1msg", data: new TextEncoder().encode(text) });
    const parsed = parse(text, { ros2 });
    writers[type] = ros2 ? new Ros2Writer(parsed) : new Ros1Writer(parsed);
  }
  const channel = async (topic, idx, type) => {
    const key = topic + "#" + idx;
    if (channels[key] === undefined)
      channels[key] = await writer.registerChannel({ topic, schemaId: schemas[type], messageEncoding: ros2 ? "cdr" : "ros1", metadata: new Map([["n", String(idx)]]) });
    return channels[key];
  };
  await channel("/empty", 0, "std_msgs/String");
  let seq = 0;
  for (const [topic, idx, type, t, msg] of messages(ros2)) {
    const channelId = await channel(topic, idx, type);
    await writer.addMessage({ channelId, sequence: seq++, logTime: ns(t), publishTime: ns(t), data: writers[type].writeMessage(msg) });
  }
  await writer.end();
  await handle.close();
}

const out = process.argv[2];
await zstd.isLoaded;
await write(out + "/mcap_ros2_zstd.mcap", { ros2: true, compression: "zstd" });
await write(out + "/mcap_ros2_lz4.mcap", { ros2: true, compression: "lz4" });
await write(out + "/mcap_ros2_unchunked.mcap", { ros2: true, chunks: false });
await write(out + "/mcap_ros2_nosummary.mcap", { ros2: true, summary: false });
await write(out + "/mcap_ros1.mcap", { ros2: false, compression: "lz4" });
