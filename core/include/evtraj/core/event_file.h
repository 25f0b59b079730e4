// Event files: Prophesee .dat (CD/TD), EVT 2.0 and EVT 3.0 .raw, and plain text "t x y p".
// API contract shared by the emulator (writer) and the recorded-data readers.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "evtraj/core/event.h"

namespace evtraj {

enum class EventFormat { kDat, kEvt2, kEvt3, kText };

// "dat", "evt2", "evt3", "txt"; parse throws evtraj::Error listing the accepted names.
std::string FormatName(EventFormat format);
EventFormat ParseFormatName(const std::string& name);

// Writes the packet atomically (temp file + rename) with a header giving the sensor size.
// EVT 3.0 writing may be unsupported (throws evtraj::Error saying so).
void WriteEvents(const std::filesystem::path& path, const EventPacket& events, EventFormat format);

struct ReadOptions {
  // Sensor size when the file does not declare one (0 = infer from the format's defaults/header).
  int width = 0;
  int height = 0;
};

// Reads a whole file, detecting the format from its header/extension. Errors name the file and
// the byte offset and say what was expected (truncated, corrupt, unknown event type,
// coordinates outside the sensor, decreasing timestamps).
EventPacket ReadEvents(const std::filesystem::path& path, const ReadOptions& options = {});

}  // namespace evtraj
