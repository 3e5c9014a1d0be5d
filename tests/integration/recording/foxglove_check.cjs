// Reads a framegraph recording with Foxglove's own readers (@mcap/core, @foxglove/rosmsg,
// @foxglove/rosmsg2-serialization) and compares the decoded transforms with what the test
// published. Run by recording_test.cc from a temporary folder where it installed those packages:
//   node foxglove_check.cjs FILE.mcap EXPECTED.json
// EXPECTED.json: {"/tf": [[transform, ...] per message, ...], "/tf_static": [...]}, a transform
// being {parent, child, sec, nanosec, t: [x, y, z], q: [x, y, z, w]}.
// Prints one line "foxglove: ok ..." and exits 0, or names the first difference and exits 1.
"use strict";
const fs = require("node:fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

function fail(message) {
  console.log(`foxglove: FAIL: ${message}`);
  process.exit(1);
}

async function main() {
  const [file, expectedFile] = process.argv.slice(2);
  const expected = JSON.parse(fs.readFileSync(expectedFile, "utf8"));
  const bytes = fs.readFileSync(file);
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(length)),
  };
  // The indexed reader: footer, summary (its CRC), chunk indexes, message indexes, chunk CRCs.
  const reader = await McapIndexedReader.Initialize({ readable });
  if (reader.header.profile !== "ros2") fail(`profile is '${reader.header.profile}', not ros2`);

  const byTopic = new Map();
  for (const channel of reader.channelsById.values()) byTopic.set(channel.topic, channel);
  const decoders = new Map();
  for (const topic of Object.keys(expected)) {
    const channel = byTopic.get(topic);
    if (!channel) fail(`no channel ${topic} (channels: ${[...byTopic.keys()].join(", ")})`);
    if (channel.messageEncoding !== "cdr") fail(`${topic}: message encoding '${channel.messageEncoding}'`);
    const schema = reader.schemasById.get(channel.schemaId);
    if (!schema) fail(`${topic}: no schema ${channel.schemaId}`);
    if (schema.name !== "tf2_msgs/msg/TFMessage") fail(`${topic}: schema '${schema.name}'`);
    if (schema.encoding !== "ros2msg") fail(`${topic}: schema encoding '${schema.encoding}'`);
    const qos = channel.metadata.get("offered_qos_profiles") ?? "";
    const wantDurability = topic.endsWith("tf_static") ? "durability: 1" : "durability: 2";
    if (!qos.includes(wantDurability)) fail(`${topic}: offered_qos_profiles lacks '${wantDurability}':\n${qos}`);
    const definitions = parse(new TextDecoder().decode(schema.data), { ros2: true });
    decoders.set(channel.id, { topic, reader: new MessageReader(definitions) });
  }

  const got = {};
  for (const topic of Object.keys(expected)) got[topic] = [];
  const seenStatic = new Set();
  let records = 0;
  for await (const message of reader.readMessages({ topics: Object.keys(expected) })) {
    records++;
    const decoder = decoders.get(message.channelId);
    // Statics are repeated at the start of every chunk with their own sequence number.
    if (decoder.topic.endsWith("tf_static")) {
      if (seenStatic.has(message.sequence)) continue;
      seenStatic.add(message.sequence);
    }
    const m = decoder.reader.readMessage(message.data);
    got[decoder.topic].push(
      m.transforms.map((t) => ({
        parent: t.header.frame_id,
        child: t.child_frame_id,
        sec: t.header.stamp.sec,
        nanosec: t.header.stamp.nanosec,
        t: [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
        q: [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w],
      })),
    );
  }
  for (const topic of Object.keys(expected)) {
    const a = JSON.stringify(got[topic]);
    const b = JSON.stringify(expected[topic]);
    if (a !== b) fail(`${topic}: decoded ${got[topic].length} messages differ from the ${expected[topic].length} published:\n got ${a.slice(0, 600)}\nwant ${b.slice(0, 600)}`);
  }

  // The stream reader: every record from start to end (the linear layout), chunk CRCs checked.
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.length));
  let streamed = 0;
  for (let r; (r = stream.nextRecord()); ) if (r.type === "Message") streamed++;
  if (!stream.done()) fail("the stream reader did not reach the footer");
  const counts = Object.entries(got).map(([t, v]) => `${t} ${v.length}`).join(", ");
  console.log(`foxglove: ok: profile ros2, ${counts} (${records} indexed and ${streamed} streamed message records)`);
}

main().catch((e) => fail(e.stack ?? String(e)));
