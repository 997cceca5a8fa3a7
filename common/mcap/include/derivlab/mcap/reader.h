#pragma once
/// @file
/// Reads an MCAP file: everything that is valid. The data section is scanned record by record
/// from the Header on; each chunk is decompressed and checked against its CRC before any of
/// its messages is delivered, and the scan stops at the first record that does not fit, does
/// not parse or fails its CRC, with a Problem that names the byte offset and what was
/// expected. A file whose writer was killed (no Data End, no summary) thus yields every
/// complete chunk. When the summary is present and its CRC matches, its Statistics and
/// indexes are used and checked against what the scan found.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "derivlab/mcap/records.h"

namespace derivlab::mcap {

/// The file cannot be read at all (missing, unreadable): "run.mcap: cannot open: No such
/// file or directory". Damage inside a readable file is a Problem instead.
class ReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One thing found wrong, at file offset `offset`: "chunk CRC 0x1234 does not match 0x5678".
struct Problem {
  std::uint64_t offset = 0;
  std::string what;
};

/// Everything read from one file.
struct Recording {
  std::string file;  ///< the path as given, for messages
  std::uint64_t file_size = 0;
  Header header;
  std::map<std::uint16_t, Schema> schemas;    ///< by id
  std::map<std::uint16_t, Channel> channels;  ///< by id
  std::vector<Message> messages;   ///< in file order (empty if ReadOptions::keep_messages is off)
  std::vector<Metadata> metadata;  ///< in file order
  std::vector<Attachment> attachments;  ///< in file order, CRC checked
  /// The counts of what was read (messages, chunks, ... delivered), whatever the summary says.
  Statistics statistics;
  /// The summary's Statistics record, when the summary is intact; a sound file's data section
  /// holds exactly these counts (a difference is a Problem).
  std::optional<Statistics> summary_statistics;
  std::uint32_t chunks_read = 0;  ///< complete, CRC-valid chunks delivered
  /// The summary's Chunk Index records (empty without an intact summary).
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  bool data_end_found = false;    ///< the scan reached the Data End record
  bool summary_intact = false;    ///< a Footer, a summary and a matching summary CRC
  std::vector<Problem> problems;  ///< empty for a sound file

  /// True when nothing is wrong with the file.
  bool ok() const { return problems.empty(); }
  /// The messages sorted by log time (stable: equal times keep file order).
  std::vector<const Message*> MessagesInLogTimeOrder() const;
  /// The channel of `m` (nullptr if its Channel record was never read).
  const Channel* ChannelOf(const Message& m) const;
  /// The schema of `channel` (nullptr for schema id 0 or a missing Schema record).
  const Schema* SchemaOf(const Channel& channel) const;
  /// "<file>: offset <offset>: <what>" for problem `p`.
  std::string Describe(const Problem& p) const;
};

/// How ReadFile hands out the messages.
struct ReadOptions {
  /// Called for each message delivered, in file order, as soon as its chunk checked out;
  /// `recording` has every Schema and Channel read so far.
  std::function<void(const Message& message, const Recording& recording)> on_message;
  /// False: messages are counted in Recording::statistics but not kept (a listing of a large
  /// file, or a reader that only uses on_message).
  bool keep_messages = true;
};

/// Reads the file at `path` (read into memory, up to the size it has when opened: a file that a
/// writer appends to can be read, and one truncated while it is read reads as a cut file). Throws ReadError only when the file cannot be
/// opened or read; every problem with its contents is in Recording::problems.
Recording ReadFile(const std::filesystem::path& path, const ReadOptions& options = {});

/// Reads an MCAP image in memory; `name` stands for the file in messages.
Recording ReadBytes(const std::uint8_t* data, std::size_t size, const std::string& name,
                    const ReadOptions& options = {});

}  // namespace derivlab::mcap
