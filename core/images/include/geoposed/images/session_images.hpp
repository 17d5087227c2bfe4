#pragma once
// The camera images of a session (../shared/spec/session-format.md: cam0/data/<t_ns>.png),
// read and written with OpenCV. The one place geoposed does image file I/O; core's
// SessionReader/SessionWriter handle the rows (cam0/data.csv) and name the files.

#include <opencv2/core/mat.hpp>

#include "geoposed/core/samples.hpp"
#include "geoposed/core/session_writer.hpp"

namespace geoposed {

/// Writes the frame's image as cam0/data/<t_ns>.png of the session `writer` writes
/// (lossless, deterministic compression) and its data.csv row. The image goes to
/// <t_ns>.png.tmp first and is renamed into place before the row is written, so a row
/// never names a partial image (a killed writer leaves at most a stray .tmp file, which
/// readers ignore). `frame.image_path` is ignored. Throws InputError naming the file
/// when it cannot be written (no row is written then).
void write_frame(SessionWriter& writer, const CameraFrame& frame, const cv::Mat& image);

/// Reads the image of a camera frame (as stored: depth and channels unchanged). Throws
/// InputError naming the file when it is missing or not a readable image.
cv::Mat load_image(const CameraFrame& frame);

}  // namespace geoposed
