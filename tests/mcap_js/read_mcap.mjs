// Reads an MCAP file with the reference TypeScript reader (@mcap/core, zstd/lz4 through
// @mcap/support) twice — streamed with CRC checks, and indexed through the summary — and decodes
// every message with its ros2msg schema by Foxglove's parser and CDR reader. Prints one line per
// fact (tests/mcap_log_test.cpp compares them with what was written); exits non-zero on any error.
//   node read_mcap.mjs FILE
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const path = process.argv[2];
if (!path) {
  console.error("usage: node read_mcap.mjs FILE");
  process.exit(2);
}
const bytes = await readFile(path);
const decompressHandlers = await loadDecompressHandlers();

// Streamed: every record in file order, chunk CRCs validated.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const streamCounts = {};
const streamChannels = new Map();
let footer = false;
for (let r; (r = stream.nextRecord()); ) {
  if (r.type === "Channel") streamChannels.set(r.id, r.topic);
  if (r.type === "Message") {
    const t = streamChannels.get(r.channelId);
    streamCounts[t] = (streamCounts[t] ?? 0) + 1;
  }
  if (r.type === "Footer") footer = true;
}
if (!stream.done()) throw new Error("stream reader: file did not end with the footer and magic");

// Indexed: the summary (chunk indexes, statistics), messages read through the indexes.
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
};
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
const topics = {};
const decoders = new Map();
for (const [id, ch] of reader.channelsById) {
  const schema = reader.schemasById.get(ch.schemaId);
  const text = new TextDecoder().decode(schema.data);
  decoders.set(id, new MessageReader(parse(text, { ros2: true })));
  topics[ch.topic] = {
    schema: schema.name,
    schemaEncoding: schema.encoding,
    messageEncoding: ch.messageEncoding,
    stream: streamCounts[ch.topic] ?? 0,
    indexed: 0,
    decoded: 0,
    sizeMismatch: 0,
    seqs: [],
    firstHeader: null,
  };
}
for await (const m of reader.readMessages({ validateCrcs: true })) {
  const ch = reader.channelsById.get(m.channelId);
  const t = topics[ch.topic];
  t.indexed += 1;
  const dec = decoders.get(m.channelId);
  const msg = dec.readMessage(m.data);
  if (dec.lastReadByteLength() !== m.data.byteLength) t.sizeMismatch += 1;
  t.decoded += 1;
  t.seqs.push(Number(msg.header.seq));
  if (!t.firstHeader)
    t.firstHeader = {
      version: msg.header.version,
      frame: msg.header.frame,
      seq: String(msg.header.seq),
      stamp_ns: String(msg.header.stamp_ns),
    };
}
// One line per fact ("key value ..."), easy to compare from C++.
const st = reader.statistics;
console.log(`profile ${reader.header.profile}`);
console.log(`footer ${footer}`);
console.log(`chunks ${reader.chunkIndexes.length}`);
console.log(`compression ${[...new Set(reader.chunkIndexes.map((c) => c.compression))].join(",")}`);
console.log(`messages ${st ? st.messageCount : "none"}`);
for (const [topic, t] of Object.entries(topics)) {
  const h = t.firstHeader ?? { version: "-", frame: "-", seq: "-", stamp_ns: "-" };
  console.log(
    `topic ${topic} schema=${t.schema} schema_encoding=${t.schemaEncoding} message_encoding=${t.messageEncoding} ` +
      `stream=${t.stream} indexed=${t.indexed} decoded=${t.decoded} size_mismatch=${t.sizeMismatch} ` +
      `first_version=${h.version} first_frame=${h.frame} first_seq=${h.seq} first_stamp_ns=${h.stamp_ns} seqs=${t.seqs.join(",")}`,
  );
}
