// Reads a derivlab MCAP file with the format's reference TypeScript reader (@mcap/core) and
// checks it against the JSON of what the C++ writer put in (reference_sample.cpp):
//   node check.mjs FILE.mcap EXPECTED.json
// the magic at both ends; the summary (McapIndexedReader checks the summary CRC) and its
// Statistics; every chunk's CRC and the data section CRC (McapStreamReader, validateCrcs);
// the per-topic counts; every message decoded with the recorded omgidl schema
// (@foxglove/omgidl-serialization) and compared field by field; metadata; the attachment (its
// CRC checked). Exits 1 naming the first difference.
import { readFileSync } from "node:fs";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { decompress } from "fzstd";

const [file, expectedPath] = process.argv.slice(2);
if (!file || !expectedPath) {
  console.error("usage: node check.mjs FILE.mcap EXPECTED.json");
  process.exit(2);
}
const bytes = new Uint8Array(readFileSync(file));
const expected = JSON.parse(readFileSync(expectedPath, "utf8"));
const decompressHandlers = { zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))) };
let failures = 0;

function check(ok, what) {
  if (!ok) {
    console.error(`${file}: ${what}`);
    failures += 1;
  }
}

function same(actual, wanted, what) {
  const a = typeof actual === "bigint" ? actual.toString() : actual;
  const w = typeof wanted === "bigint" ? wanted.toString() : wanted;
  check(a === w, `${what}: ${a} (reference reader) != ${w} (written)`);
}

// Magic at both ends.
const magic = [0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a];
check(magic.every((b, i) => bytes[i] === b), "leading magic \\x89MCAP0\\r\\n missing");
check(magic.every((b, i) => bytes[bytes.length - 8 + i] === b), "trailing magic missing");

// Every record front to back, every CRC checked (chunks, data section, attachment).
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const streamCounts = {};
let streamChunks = 0;
let dataEnd = false;
for (let record; (record = stream.nextRecord()); ) {
  if (record.type === "Message") streamCounts[record.channelId] = (streamCounts[record.channelId] ?? 0) + 1;
  if (record.type === "DataEnd") dataEnd = true;
}
check(stream.done(), "the stream reader did not reach the end of the file");
check(dataEnd, "no DataEnd record");

// The indexed reader: footer, summary (its CRC), statistics, chunk indexes.
const reader = await McapIndexedReader.Initialize({
  readable: {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  },
  decompressHandlers,
});
same(reader.header.library.startsWith("derivlab "), true, "header library names derivlab");
same(reader.header.profile, "", "header profile");
const stats = reader.statistics;
check(stats !== undefined, "no Statistics record in the summary");
same(stats.messageCount, BigInt(expected.message_count), "Statistics message_count");
same(stats.chunkCount, expected.chunk_count, "Statistics chunk_count");
same(reader.chunkIndexes.length, expected.chunk_count, "Chunk Index records");
same(stats.channelCount, Object.keys(expected.counts).length, "Statistics channel_count");
same(stats.schemaCount, 1, "Statistics schema_count");
same(stats.metadataCount, expected.metadata.length, "Statistics metadata_count");
same(stats.attachmentCount, expected.attachments.length, "Statistics attachment_count");
for (const [topic, count] of Object.entries(expected.counts)) {
  const channel = [...reader.channelsById.values()].find((c) => c.topic === topic);
  check(channel !== undefined, `no channel ${topic}`);
  if (!channel) continue;
  same(channel.messageEncoding, "cdr", `${topic} message encoding`);
  same(stats.channelMessageCounts.get(channel.id), BigInt(count), `${topic} Statistics count`);
  same(streamCounts[channel.id], count, `${topic} messages read front to back`);
}

// Every message, in log-time order, decoded with its channel's recorded IDL.
const decoders = new Map();
for (const channel of reader.channelsById.values()) {
  const schema = reader.schemasById.get(channel.schemaId);
  same(schema.encoding, "omgidl", `${channel.topic} schema encoding`);
  same(schema.name, expected.schema_name, `${channel.topic} schema name`);
  const idl = new TextDecoder().decode(schema.data);
  decoders.set(channel.id, new MessageReader(schema.name, parseIDL(idl)));
}
const wanted = [...expected.messages].sort((a, b) => (BigInt(a.log_time) < BigInt(b.log_time) ? -1 : 1));
let i = 0;
for await (const message of reader.readMessages({ validateCrcs: true })) {
  const w = wanted[i];
  const where = `message ${i}`;
  i += 1;
  if (!w) continue;
  const channel = reader.channelsById.get(message.channelId);
  same(channel.topic, w.topic, `${where} topic`);
  same(message.sequence, w.sequence, `${where} sequence`);
  same(message.logTime, BigInt(w.log_time), `${where} log_time`);
  same(message.publishTime, BigInt(w.publish_time), `${where} publish_time`);
  const decoded = decoders.get(message.channelId).readMessage(message.data);
  for (const [field, value] of Object.entries(w.fields)) {
    const got = decoded[field];
    if (Array.isArray(value)) {
      same(JSON.stringify(Array.from(got ?? [])), JSON.stringify(value), `${where} ${field}`);
    } else if (field === "stamp_ns") {
      same(BigInt(got), BigInt(value), `${where} ${field}`);
    } else {
      same(got, value, `${where} ${field}`);
    }
  }
  if (failures > 20) break;
}
same(i, expected.messages.length, "messages read through the index");

// Metadata and attachments.
const metadata = [];
for await (const m of reader.readMetadata()) metadata.push(m);
same(metadata.length, expected.metadata.length, "metadata records");
for (const [k, m] of expected.metadata.entries()) {
  same(metadata[k]?.name, m.name, `metadata ${k} name`);
  same(JSON.stringify(Object.fromEntries([...(metadata[k]?.metadata ?? new Map())].sort())),
       JSON.stringify(Object.fromEntries(Object.entries(m.metadata).sort())), `metadata ${k} map`);
}
const attachments = [];
for await (const a of reader.readAttachments({ validateCrcs: true })) attachments.push(a);
same(attachments.length, expected.attachments.length, "attachments");
for (const [k, a] of expected.attachments.entries()) {
  same(attachments[k]?.name, a.name, `attachment ${k} name`);
  same(attachments[k]?.mediaType, a.media_type, `attachment ${k} media type`);
  same(new TextDecoder().decode(attachments[k]?.data), a.text, `attachment ${k} data`);
}

if (failures > 0) {
  console.error(`${file}: ${failures} difference(s) with the reference reader`);
  process.exit(1);
}
console.log(`${file}: @mcap/core ${reader.header.library}: ${i} messages on ` +
            `${reader.channelsById.size} channels in ${reader.chunkIndexes.length} chunks, ` +
            `all CRCs valid, every message decoded and equal to what was written`);
