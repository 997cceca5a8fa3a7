// The other direction: the format's reference TypeScript writer (@mcap/core McapWriter, stored
// chunks) writes a file for derivlab's reader to check. Every message of a derivlab file (the
// one check.mjs verified) is decoded with its recorded IDL and encoded again with
// @foxglove/omgidl-serialization's MessageWriter; schemas, channels, metadata and attachments
// are copied.   node rewrite.mjs IN.mcap OUT.mcap
import { readFileSync, writeFileSync } from "node:fs";
import { McapIndexedReader, McapWriter, TempBuffer } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader, MessageWriter } from "@foxglove/omgidl-serialization";
import { decompress } from "fzstd";

const [input, output] = process.argv.slice(2);
if (!input || !output) {
  console.error("usage: node rewrite.mjs IN.mcap OUT.mcap");
  process.exit(2);
}
const bytes = new Uint8Array(readFileSync(input));
const reader = await McapIndexedReader.Initialize({
  readable: {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  },
  decompressHandlers: { zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))) },
});

const writable = new TempBuffer();
const writer = new McapWriter({ writable, chunkSize: 4096 });
await writer.start({ profile: "", library: "@mcap/core McapWriter" });
const schemaIds = new Map();
for (const schema of reader.schemasById.values()) {
  schemaIds.set(schema.id, await writer.registerSchema({
    name: schema.name, encoding: schema.encoding, data: schema.data }));
}
const channels = new Map();
for (const channel of reader.channelsById.values()) {
  const schema = reader.schemasById.get(channel.schemaId);
  const definitions = parseIDL(new TextDecoder().decode(schema.data));
  channels.set(channel.id, {
    id: await writer.registerChannel({
      topic: channel.topic, messageEncoding: channel.messageEncoding,
      schemaId: schemaIds.get(channel.schemaId), metadata: channel.metadata }),
    decode: new MessageReader(schema.name, definitions),
    encode: new MessageWriter(schema.name, definitions),
  });
}
for await (const m of reader.readMessages()) {
  const c = channels.get(m.channelId);
  await writer.addMessage({
    channelId: c.id, sequence: m.sequence, logTime: m.logTime, publishTime: m.publishTime,
    data: c.encode.writeMessage(c.decode.readMessage(m.data)) });
}
for await (const m of reader.readMetadata()) await writer.addMetadata(m);
for await (const a of reader.readAttachments()) await writer.addAttachment(a);
await writer.end();
writeFileSync(output, writable.get());
console.log(`${output}: written by @mcap/core McapWriter from ${input}`);
