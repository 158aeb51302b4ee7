#!/usr/bin/env node
// Decodes every message of an MCAP recording with the MCAP ecosystem's own
// libraries (@mcap/core, @foxglove/omgidl-parser, @foxglove/omgidl-serialization),
// independently of Toehold's C++ reader: CRCs validated, both the indexed
// (summary) and the streaming (record by record) readers, one JSON line per
// message: {"topic", "sequence", "log_time", "publish_time", "message"}.
// With --metadata OUT, the file's Metadata records as the indexed reader
// finds them through the summary's Metadata Indexes (checked against the
// streaming reader's records and the statistics' metadata count) go to OUT
// as JSON: [{"name", "metadata": {key: value}}, ...].
//   node deploy/tools/mcap-decode.mjs recording.mcap [--metadata metadata.json] > decoded.jsonl
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { decompress as zstdDecompress } from "fzstd";
import { open, readFile, writeFile } from "node:fs/promises";

const args = process.argv.slice(2);
let path, metadataOut, bad = false;
for (let i = 0; i < args.length; ++i) {
  if (args[i] === "--metadata" && i + 1 < args.length) metadataOut = args[++i];
  else if (!path && !args[i].startsWith("--")) path = args[i];
  else bad = true;
}
if (!path || bad) {
  console.error("usage: mcap-decode.mjs FILE [--metadata OUT.json]");
  process.exit(2);
}
const decompressHandlers = {
  zstd: (data, size) => {
    const out = zstdDecompress(data);
    if (BigInt(out.length) !== size) throw new Error(`zstd: expected ${size} bytes, got ${out.length}`);
    return out;
  },
};

const handle = await open(path, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, size) => {
    const buf = new Uint8Array(Number(size));
    const { bytesRead } = await handle.read(buf, 0, Number(size), Number(offset));
    if (bytesRead !== Number(size)) throw new Error(`short read at ${offset}`);
    return buf;
  },
};

const readers = new Map();
function readerFor(channel, schema) {
  let r = readers.get(channel.id);
  if (!r) {
    if (schema.encoding !== "omgidl") throw new Error(`channel ${channel.topic}: schema encoding ${schema.encoding}`);
    if (channel.messageEncoding !== "cdr") throw new Error(`channel ${channel.topic}: encoding ${channel.messageEncoding}`);
    const defs = parseIDL(new TextDecoder().decode(schema.data));
    r = new MessageReader(schema.name, defs);
    readers.set(channel.id, r);
  }
  return r;
}

const json = (value) =>
  JSON.stringify(value, (_k, v) =>
    typeof v === "bigint" ? v.toString() : ArrayBuffer.isView(v) ? Array.from(v, (x) => (typeof x === "bigint" ? x.toString() : x)) : v,
  );

// 1. Indexed reader: footer, summary (CRC), chunk indexes, chunk CRCs.
const indexed = await McapIndexedReader.Initialize({ readable, decompressHandlers });
let count = 0;
const lines = [];
for await (const m of indexed.readMessages({ validateCrcs: true })) {
  const channel = indexed.channelsById.get(m.channelId);
  const schema = indexed.schemasById.get(channel.schemaId);
  const decoded = readerFor(channel, schema).readMessage(m.data);
  lines.push(
    json({ topic: channel.topic, sequence: m.sequence, log_time: m.logTime, publish_time: m.publishTime, message: decoded }),
  );
  ++count;
}
const expected = indexed.statistics ? Number(indexed.statistics.messageCount) : count;
if (count !== expected) throw new Error(`indexed reader: ${count} messages, statistics say ${expected}`);

// 2. Streaming reader over the whole file: every record in order, CRCs on.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(await readFile(path));
let streamed = 0;
const streamedMetadata = [];
for (let rec; (rec = stream.nextRecord()); ) {
  if (rec.type === "Message") ++streamed;
  if (rec.type === "Metadata") streamedMetadata.push({ name: rec.name, metadata: Object.fromEntries(rec.metadata) });
}
if (!stream.done()) throw new Error("streaming reader: the file did not end with a footer and magic");
if (streamed !== count) throw new Error(`streaming reader saw ${streamed} messages, indexed reader ${count}`);

// 3. Metadata: through the summary's Metadata Index records (the indexed
// reader checks each points at a Metadata record), the same as streamed.
const metadata = [];
for await (const m of indexed.readMetadata()) metadata.push({ name: m.name, metadata: Object.fromEntries(m.metadata) });
if (JSON.stringify(metadata) !== JSON.stringify(streamedMetadata)) {
  throw new Error(`indexed reader's metadata ${JSON.stringify(metadata.map((m) => m.name))} differ from the streamed ` +
                  `${JSON.stringify(streamedMetadata.map((m) => m.name))}`);
}
if (indexed.statistics && Number(indexed.statistics.metadataCount) !== metadata.length) {
  throw new Error(`indexed reader: ${metadata.length} metadata records, statistics say ${indexed.statistics.metadataCount}`);
}
if (metadataOut) await writeFile(metadataOut, JSON.stringify(metadata, null, 1) + "\n");

process.stdout.write(lines.join("\n") + (lines.length ? "\n" : ""));
console.error(`mcap-decode: ${count} messages decoded, ${metadata.length} metadata records, CRCs valid`);
await handle.close();
