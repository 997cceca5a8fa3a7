// Reads a derivlab-recorder file with the format's reference TypeScript reader and decodes
// every message with the omgidl schema recorded for its channel, as Foxglove does:
//   node recording.mjs FILE.mcap
// Checks the summary's counts against the messages read, decodes each message (a message that
// does not decode is a failure) and checks the measurements' sample index is gap-free and
// t_s = seq * ts_s. Prints the messages per topic and one decoded measurement. Exits 1 naming
// the first problems.
import { readFileSync } from "node:fs";
import { McapIndexedReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { decompress } from "fzstd";

const [file] = process.argv.slice(2);
if (!file) {
  console.error("usage: node recording.mjs FILE.mcap");
  process.exit(2);
}
const bytes = new Uint8Array(readFileSync(file));
const decompressHandlers = { zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))) };
const reader = await McapIndexedReader.Initialize({
  readable: {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  },
  decompressHandlers,
});
let failures = 0;
const fail = (what) => {
  failures += 1;
  if (failures <= 20) console.error(`${file}: ${what}`);
};
const decoders = new Map();
for (const channel of reader.channelsById.values()) {
  const schema = reader.schemasById.get(channel.schemaId);
  if (schema?.encoding !== "omgidl" || channel.messageEncoding !== "cdr") {
    fail(`${channel.topic}: schema ${schema?.encoding} / encoding ${channel.messageEncoding}`);
    continue;
  }
  decoders.set(channel.id, new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data))));
}
const counts = {};
const lastSeq = new Map();
let example;
for await (const m of reader.readMessages({ validateCrcs: true })) {
  const topic = reader.channelsById.get(m.channelId).topic;
  counts[topic] = (counts[topic] ?? 0) + 1;
  let d;
  try {
    d = decoders.get(m.channelId).readMessage(m.data);
  } catch (e) {
    fail(`${topic} message ${m.sequence}: does not decode: ${e.message}`);
    continue;
  }
  if (topic === "derivlab/measurement") {
    const seq = BigInt(d.seq);
    const prev = lastSeq.get(d.source);
    if (prev !== undefined && seq !== prev + 1n) fail(`measurement of ${d.source}: seq ${seq} after ${prev}`);
    lastSeq.set(d.source, seq);
    if (Math.abs(d.t_s - Number(seq) * d.ts_s) > 1e-9) fail(`measurement ${seq}: t_s ${d.t_s} != seq * ts_s`);
    example ??= d;
  }
}
for (const [id, n] of reader.statistics.channelMessageCounts) {
  const topic = reader.channelsById.get(id).topic;
  if (BigInt(counts[topic] ?? 0) !== n) fail(`${topic}: ${counts[topic] ?? 0} messages read, summary says ${n}`);
}
console.log(JSON.stringify({ counts, measurement: example }, (k, v) => (typeof v === "bigint" ? v.toString() : v), 1));
if (failures > 0) {
  console.error(`${file}: ${failures} problem(s)`);
  process.exit(1);
}
