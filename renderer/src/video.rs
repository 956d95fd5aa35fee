//! Videos of rendered frames: GIF with the `gif` crate (no other program
//! needed), MP4 and WebM through ffmpeg when it is installed. The file is
//! written beside its path and renamed into place when complete, so a video
//! that exists is whole.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::image::Image;

/// The highest frame rate GIF players show (a delay under 2 centiseconds is
/// drawn as 10 by most of them).
pub const GIF_MAX_FPS: f64 = 50.0;

enum Sink {
    Gif(gif::Encoder<BufWriter<std::fs::File>>),
    Ffmpeg {
        child: Child,
        stdin: BufWriter<ChildStdin>,
    },
}

pub struct Video {
    path: PathBuf,
    tmp: PathBuf,
    size: (u32, u32),
    delay_cs: u16,
    sink: Option<Sink>,
    frames: u64,
}

/// The ffmpeg output format and codec arguments for a file extension.
fn ffmpeg_format(ext: &str) -> Option<&'static [&'static str]> {
    match ext {
        "mp4" | "mov" => Some(&["-c:v", "libx264", "-crf", "20", "-f", "mp4"]),
        "webm" => Some(&[
            "-c:v",
            "libvpx-vp9",
            "-b:v",
            "0",
            "-crf",
            "32",
            "-f",
            "webm",
        ]),
        "mkv" => Some(&["-c:v", "libx264", "-crf", "20", "-f", "matroska"]),
        _ => None,
    }
}

/// Checks that `path` names a video this build can write, before any frame is
/// drawn: a known extension, and ffmpeg installed for the formats that need it.
pub fn check(path: &Path) -> Result<(), String> {
    let ext = extension(path);
    if ext == "gif" {
        return Ok(());
    }
    if ffmpeg_format(&ext).is_none() {
        return Err(format!(
            "{}: unknown video format `.{ext}`: use .gif (built in), or .mp4, .webm, .mkv (with ffmpeg)",
            path.display()
        ));
    }
    let found = Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !found {
        return Err(format!(
            "{}: writing .{ext} needs ffmpeg, which is not installed: `apt-get install ffmpeg`, \
             or write a GIF (e.g. --video {}), which needs no other program",
            path.display(),
            path.with_extension("gif").display()
        ));
    }
    Ok(())
}

/// Whether `path` names a GIF.
pub fn extension_is_gif(path: &Path) -> bool {
    extension(path) == "gif"
}

fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

impl Video {
    /// Starts a video of `size` images at `fps` frames per second.
    pub fn create(path: &Path, size: (u32, u32), fps: f64) -> Result<Self, String> {
        check(path)?;
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create the folder {}: {e}", parent.display()))?;
        }
        let ext = extension(path);
        let tmp = PathBuf::from(format!("{}.part", path.display()));
        let fail = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", tmp.display());
        let sink = if ext == "gif" {
            let (w, h) = (
                u16::try_from(size.0).map_err(|_| "a GIF is at most 65535 pixels wide")?,
                u16::try_from(size.1).map_err(|_| "a GIF is at most 65535 pixels high")?,
            );
            let file = std::fs::File::create(&tmp).map_err(|e| fail(&e))?;
            let mut enc =
                gif::Encoder::new(BufWriter::new(file), w, h, &[]).map_err(|e| fail(&e))?;
            enc.set_repeat(gif::Repeat::Infinite)
                .map_err(|e| fail(&e))?;
            Sink::Gif(enc)
        } else {
            let args = ffmpeg_format(&ext).expect("checked");
            let mut child = Command::new("ffmpeg")
                .args([
                    "-y",
                    "-loglevel",
                    "error",
                    "-f",
                    "rawvideo",
                    "-pix_fmt",
                    "rgba",
                ])
                .args(["-s", &format!("{}x{}", size.0, size.1)])
                .args(["-framerate", &format!("{fps}"), "-i", "-"])
                // yuv420p, what players expect, needs even sides.
                .args([
                    "-vf",
                    "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                    "-pix_fmt",
                    "yuv420p",
                ])
                .args(args)
                .arg(&tmp)
                .stdin(Stdio::piped())
                .stdout(Stdio::null())
                .spawn()
                .map_err(|e| format!("cannot start ffmpeg: {e}"))?;
            let stdin = BufWriter::new(child.stdin.take().expect("piped stdin"));
            Sink::Ffmpeg { child, stdin }
        };
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            size,
            delay_cs: (100.0 / fps).round().clamp(2.0, 65535.0) as u16,
            sink: Some(sink),
            frames: 0,
        })
    }

    /// Appends one image (of the size the video was created with).
    pub fn push(&mut self, image: &Image) -> Result<(), String> {
        if (image.width, image.height) != self.size {
            return Err(format!(
                "a {}x{} image for a {}x{} video",
                image.width, image.height, self.size.0, self.size.1
            ));
        }
        let tmp = &self.tmp;
        let fail = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", tmp.display());
        match self.sink.as_mut().expect("open until finished") {
            Sink::Gif(enc) => {
                let mut rgba = image.rgba.clone();
                // Speed 10 of 1-30: the quantiser's usual trade of colour for time.
                let mut frame = gif::Frame::from_rgba_speed(
                    self.size.0 as u16,
                    self.size.1 as u16,
                    &mut rgba,
                    10,
                );
                frame.delay = self.delay_cs;
                enc.write_frame(&frame).map_err(|e| fail(&e))?;
            }
            Sink::Ffmpeg { stdin, .. } => stdin
                .write_all(&image.rgba)
                .map_err(|e| format!("ffmpeg stopped taking frames: {e}"))?,
        }
        self.frames += 1;
        Ok(())
    }

    /// Completes the file and moves it into place; returns its path.
    pub fn finish(mut self) -> Result<PathBuf, String> {
        let tmp = self.tmp.clone();
        let fail = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", tmp.display());
        match self.sink.take().expect("open until finished") {
            Sink::Gif(enc) => {
                let mut w = enc.into_inner().map_err(|e| fail(&e))?;
                w.flush().map_err(|e| fail(&e))?;
                w.get_ref().sync_all().map_err(|e| fail(&e))?;
            }
            Sink::Ffmpeg { mut child, stdin } => {
                drop(stdin.into_inner().map_err(|e| fail(&e.error()))?);
                let status = child.wait().map_err(|e| fail(&e))?;
                if !status.success() {
                    return Err(format!(
                        "ffmpeg failed ({status}) writing {}; its messages are above",
                        self.path.display()
                    ));
                }
            }
        }
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| format!("cannot move {} into place: {e}", self.path.display()))?;
        Ok(self.path.clone())
    }

    pub fn frames(&self) -> u64 {
        self.frames
    }
}

impl Drop for Video {
    /// A video not finished (an error, Ctrl-C) leaves no partial file.
    fn drop(&mut self) {
        if let Some(sink) = self.sink.take() {
            if let Sink::Ffmpeg { mut child, stdin } = sink {
                drop(stdin);
                let _ = child.wait();
            }
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gif_is_written_whole_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("wcsph-video-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("v.gif");
        let image = |c: u8| Image {
            width: 8,
            height: 4,
            rgba: [c, 0, 255 - c, 255].repeat(32),
        };
        let mut v = Video::create(&path, (8, 4), 30.0).unwrap();
        v.push(&image(0)).unwrap();
        v.push(&image(200)).unwrap();
        assert!(
            v.push(&Image {
                width: 2,
                height: 2,
                rgba: vec![0; 16]
            })
            .is_err()
        );
        assert!(!path.exists(), "the video appears only when finished");
        assert_eq!(v.finish().unwrap(), path);
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut d = opts.read_info(std::fs::File::open(&path).unwrap()).unwrap();
        let mut n = 0;
        while let Some(f) = d.read_next_frame().unwrap() {
            assert_eq!(f.delay, 3, "30 frames/s is 3 centiseconds a frame");
            n += 1;
        }
        assert_eq!(n, 2);
        // Dropped unfinished: no file, no partial file.
        let other = dir.join("w.gif");
        drop(Video::create(&other, (8, 4), 30.0).unwrap());
        assert!(!other.exists() && !dir.join("w.gif.part").exists());
        assert!(
            check(&dir.join("x.avi"))
                .unwrap_err()
                .contains("unknown video format")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
