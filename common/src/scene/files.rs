//! Files a scene refers to, read the same way by validation and by the solver.

use std::path::Path;

/// The triangles of every object of an OBJ file (faces triangulated), in file
/// units. An unreadable file or one without faces is an error.
pub fn read_obj(path: &Path) -> Result<Vec<[[f64; 3]; 3]>, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(path, &options)
        .map_err(|e| format!("cannot read the OBJ file {}: {e}", path.display()))?;
    let mut triangles = Vec::new();
    for m in &models {
        let p = &m.mesh.positions;
        let vertex = |i: u32| {
            let i = i as usize * 3;
            [p[i] as f64, p[i + 1] as f64, p[i + 2] as f64]
        };
        for f in m.mesh.indices.chunks_exact(3) {
            triangles.push([vertex(f[0]), vertex(f[1]), vertex(f[2])]);
        }
    }
    if triangles.is_empty() {
        return Err(format!(
            "the OBJ file {} has no faces (a closed triangle mesh is expected)",
            path.display()
        ));
    }
    Ok(triangles)
}

/// A grayscale image with values in [0, 1].
pub struct GrayImage {
    pub width: usize,
    pub height: usize,
    /// Values in [0, 1], row-major.
    pub values: Vec<f64>,
}

impl GrayImage {
    /// Bilinear value at pixel coordinates (u, v), clamped to the image.
    pub fn bilinear(&self, u: f64, v: f64) -> f64 {
        let u = u.clamp(0.0, (self.width - 1) as f64);
        let v = v.clamp(0.0, (self.height - 1) as f64);
        let (i, k) = (u.floor() as usize, v.floor() as usize);
        let (i1, k1) = ((i + 1).min(self.width - 1), (k + 1).min(self.height - 1));
        let (fu, fv) = (u - i as f64, v - k as f64);
        let at = |i: usize, k: usize| self.values[k * self.width + i];
        let a = at(i, k) * (1.0 - fu) + at(i1, k) * fu;
        let b = at(i, k1) * (1.0 - fu) + at(i1, k1) * fu;
        a * (1.0 - fv) + b * fv
    }
}

/// Reads a grayscale (or RGB, by luminance) PNG of at least 2 x 2 pixels.
pub fn read_gray_png(path: &Path) -> Result<GrayImage, String> {
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("{} is not a readable PNG: {e}", path.display()))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| format!("{}: the image is too large", path.display()))?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| format!("{}: cannot decode the PNG: {e}", path.display()))?;
    let (width, height) = (info.width as usize, info.height as usize);
    if width < 2 || height < 2 {
        return Err(format!(
            "{}: a heightfield image needs at least 2 x 2 pixels",
            path.display()
        ));
    }
    let channels = info.color_type.samples();
    let wide = info.bit_depth == png::BitDepth::Sixteen;
    let sample = |idx: usize| -> f64 {
        if wide {
            u16::from_be_bytes([buf[2 * idx], buf[2 * idx + 1]]) as f64 / 65535.0
        } else {
            buf[idx] as f64 / 255.0
        }
    };
    let mut values = Vec::with_capacity(width * height);
    for p in 0..width * height {
        let base = p * channels;
        let v = match channels {
            1 | 2 => sample(base),
            _ => 0.2126 * sample(base) + 0.7152 * sample(base + 1) + 0.0722 * sample(base + 2),
        };
        values.push(v);
    }
    Ok(GrayImage {
        width,
        height,
        values,
    })
}

/// A terrain height function y = f(x, z).
pub type HeightFn = Box<dyn Fn(f64, f64) -> Result<f64, String> + Send + Sync>;

/// The terrain height y = f(x, z) of a heightfield boundary: its formula, or its
/// image (black = `height[0]`, white = `height[1]`, column u along x, row v along z).
pub fn terrain_height(
    min: [f64; 2],
    max: [f64; 2],
    image: Option<&Path>,
    height: Option<[f64; 2]>,
    formula: Option<&str>,
) -> Result<HeightFn, String> {
    match (image, formula) {
        (Some(path), _) => {
            let img = read_gray_png(path)?;
            let [lo, hi] = height.unwrap_or([0.0, 1.0]);
            Ok(Box::new(move |x, z| {
                let u = (x - min[0]) / (max[0] - min[0]) * (img.width - 1) as f64;
                let v = (z - min[1]) / (max[1] - min[1]) * (img.height - 1) as f64;
                Ok(lo + (hi - lo) * img.bilinear(u, v))
            }))
        }
        (None, Some(f)) => {
            let f = f.to_string();
            Ok(Box::new(move |x, z| super::formula::eval_height(&f, x, z)))
        }
        (None, None) => Err("a heightfield needs `image` or `formula`".to_string()),
    }
}

/// Terrain heights on the regular (x, z) lattice of at most `spacing` over
/// [min, max]: (points along x, points along z, heights row by row in z).
pub fn terrain_lattice(
    min: [f64; 2],
    max: [f64; 2],
    spacing: f64,
    f: impl Fn(f64, f64) -> Result<f64, String>,
) -> Result<(usize, usize, Vec<f64>), String> {
    let nx = ((max[0] - min[0]) / spacing).ceil().max(1.0) as usize + 1;
    let nz = ((max[1] - min[1]) / spacing).ceil().max(1.0) as usize + 1;
    let mut heights = Vec::with_capacity(nx * nz);
    for k in 0..nz {
        for i in 0..nx {
            let x = min[0] + (max[0] - min[0]) * i as f64 / (nx - 1) as f64;
            let z = min[1] + (max[1] - min[1]) * k as f64 / (nz - 1) as f64;
            heights.push(f(x, z)?);
        }
    }
    Ok((nx, nz, heights))
}
