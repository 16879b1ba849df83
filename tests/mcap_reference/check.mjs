// The project's reference-reader check of a Vantage MCAP file (tests/mcap_reference/README.md).
//
//   node check.mjs FILE.mcap [EXPECTED.json]
//
// Reads FILE twice with the MCAP reference reader (@mcap/core): streamed record by record with
// every CRC checked, and through its summary and indexes; decodes every message with Foxglove's
// OMG IDL parser and CDR reader from the schema stored in the file. With EXPECTED.json (written by
// the C++ side: every message's fields as vantage::tools::JsonStyle::kExact gives them, plus the
// file's metadata and attachments) it compares each decoded message field by field. Prints one
// JSON line; exits 0 only when everything holds.
import { open, readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";

const [file, expectedFile] = process.argv.slice(2);
if (!file) {
  console.error("usage: node check.mjs FILE.mcap [EXPECTED.json]");
  process.exit(2);
}
const problems = [];
const out = { file, streamed_records: 0, messages: 0, compared: 0, channels: {}, problems };
const problem = (p) => { if (problems.length < 50) problems.push(p); };

// Compares a decoded value with the expected JSON value; returns the first difference or null.
// Expected encodings (JsonStyle::kExact): uint64 as decimal strings, enums as numbers, non-finite
// floats as "nan" / "inf" / "-inf", float32 as the double it widens to.
function compare(decoded, expected, path) {
  if (typeof decoded === "bigint") {
    return typeof expected === "string" && BigInt(expected) === decoded ? null
      : `${path}: decoded ${decoded}n, expected ${JSON.stringify(expected)}`;
  }
  if (typeof decoded === "number") {
    if (expected === "nan") return Number.isNaN(decoded) ? null : `${path}: decoded ${decoded}, expected NaN`;
    if (expected === "inf") return decoded === Infinity ? null : `${path}: decoded ${decoded}, expected +Inf`;
    if (expected === "-inf") return decoded === -Infinity ? null : `${path}: decoded ${decoded}, expected -Inf`;
    return decoded === expected ? null : `${path}: decoded ${decoded}, expected ${JSON.stringify(expected)}`;
  }
  if (typeof decoded === "string" || typeof decoded === "boolean") {
    return decoded === expected ? null : `${path}: decoded ${JSON.stringify(decoded)}, expected ${JSON.stringify(expected)}`;
  }
  if (ArrayBuffer.isView(decoded) || Array.isArray(decoded)) {
    if (!Array.isArray(expected)) return `${path}: decoded an array of ${decoded.length}, expected ${JSON.stringify(expected)}`;
    if (decoded.length !== expected.length) return `${path}: decoded ${decoded.length} elements, expected ${expected.length}`;
    for (let i = 0; i < decoded.length; i++) {
      const d = compare(decoded[i], expected[i], `${path}[${i}]`);
      if (d) return d;
    }
    return null;
  }
  if (decoded !== null && typeof decoded === "object") {
    if (expected === null || typeof expected !== "object" || Array.isArray(expected)) {
      return `${path}: decoded a struct, expected ${JSON.stringify(expected)}`;
    }
    const dk = Object.keys(decoded).sort();
    const ek = Object.keys(expected).sort();
    if (dk.join() !== ek.join()) return `${path}: decoded fields [${dk}], expected [${ek}]`;
    for (const k of dk) {
      const d = compare(decoded[k], expected[k], `${path}.${k}`);
      if (d) return d;
    }
    return null;
  }
  return `${path}: decoded ${String(decoded)} of type ${typeof decoded}`;
}

const expected = expectedFile ? JSON.parse(await readFile(expectedFile, "utf8")) : undefined;
const decompressHandlers = await loadDecompressHandlers();

// 1. Streamed: every record, CRCs validated (chunks, attachments, data section, summary).
const bytes = new Uint8Array(await readFile(file));
try {
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  for (let r; (r = stream.nextRecord()); ) out.streamed_records++;
  if (!stream.done()) problem("stream reader: the file does not end with a footer and magic");
} catch (e) {
  problem(`stream reader: ${e.message}`);
}

// 2. Indexed: summary, chunk indexes, every message decoded from the schema in the file.
const fh = await open(file, "r");
const readable = {
  size: async () => BigInt((await fh.stat()).size),
  read: async (offset, size) => {
    const buf = new Uint8Array(Number(size));
    await fh.read(buf, 0, Number(size), Number(offset));
    return buf;
  },
};
try {
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  if (reader.chunkIndexes.length === 0) problem("no chunk indexes (summary missing?)");
  const decoders = new Map();
  for (const [id, ch] of reader.channelsById) {
    const schema = reader.schemasById.get(ch.schemaId);
    out.channels[ch.topic] = { schema: schema?.name, messages: 0 };
    if (!schema) { problem(`${ch.topic}: no schema`); continue; }
    if (schema.encoding !== "omgidl") problem(`${ch.topic}: schema encoding ${schema.encoding}, expected omgidl`);
    if (ch.messageEncoding !== "cdr") problem(`${ch.topic}: message encoding ${ch.messageEncoding}, expected cdr`);
    try {
      decoders.set(id, new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data))));
    } catch (e) {
      problem(`${ch.topic}: schema ${schema.name} does not parse: ${e.message}`);
    }
  }
  let last = -1n;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(m.channelId);
    const index = out.messages++;
    out.channels[ch.topic].messages++;
    if (m.logTime < last) problem(`message ${index}: out of log-time order`);
    last = m.logTime;
    const decoder = decoders.get(m.channelId);
    if (!decoder) continue;
    let decoded;
    try {
      decoded = decoder.readMessage(m.data);
    } catch (e) {
      problem(`message ${index} on ${ch.topic}: does not decode: ${e.message}`);
      continue;
    }
    if (!expected) continue;
    const want = expected.messages[index];
    if (!want) { problem(`message ${index} on ${ch.topic}: not in the expected list`); continue; }
    const envelope = [
      [ch.topic, want.topic, "topic"],
      [BigInt(m.sequence), BigInt(want.sequence), "sequence"],
      [m.logTime, BigInt(want.log_time_ns), "log_time_ns"],
      [m.publishTime, BigInt(want.publish_time_ns), "publish_time_ns"],
      [reader.schemasById.get(ch.schemaId)?.name, want.schema, "schema"],
    ];
    for (const [got, w, what] of envelope) {
      if (got !== w) problem(`message ${index}: ${what} ${got}, expected ${w}`);
    }
    const diff = compare(decoded, want.message, `message ${index} (${want.schema})`);
    if (diff) problem(diff); else out.compared++;
  }
  if (reader.statistics && BigInt(out.messages) !== reader.statistics.messageCount) {
    problem(`statistics say ${reader.statistics.messageCount} messages, the index gave ${out.messages}`);
  }
  if (expected) {
    if (out.messages !== expected.messages.length) problem(`${out.messages} messages, expected ${expected.messages.length}`);
    const metadata = [];
    for await (const md of reader.readMetadata()) metadata.push({ name: md.name, metadata: Object.fromEntries(md.metadata) });
    const metadataDiff = compare(metadata, expected.metadata, "metadata");
    if (metadataDiff) problem(metadataDiff);
    const attachments = [];
    for await (const a of reader.readAttachments({ validateCrcs: true })) {
      attachments.push({ name: a.name, media_type: a.mediaType, size: a.data.length,
                         data_hex: Buffer.from(a.data).toString("hex") });
    }
    const attachmentDiff = compare(attachments, expected.attachments, "attachments");
    if (attachmentDiff) problem(attachmentDiff);
  }
} catch (e) {
  problem(`indexed reader: ${e.message}`);
}
await fh.close();
if (out.messages === 0) problem("no messages");
console.log(JSON.stringify(out));
process.exit(problems.length === 0 ? 0 : 1);
