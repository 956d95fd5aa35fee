//! The rectangle of a buffer the particles can cover: the passes that only
//! change water texels (the splat's resolve, the depth smoothing, the water
//! surface, the particles' shadow merge) draw inside it alone. Outside it their
//! targets keep the value they are cleared to, which is what those passes
//! write where there is no water; on a CPU rasteriser a pass costs in
//! proportion to the texels it shades.

use glam::{Mat4, Vec3, Vec4};

/// A rectangle of texels: corner `x`, `y` (top left), `width` x `height`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl Rect {
    pub fn whole(size: (u32, u32)) -> Self {
        Self {
            x: 0,
            y: 0,
            width: size.0,
            height: size.1,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.width == 0 || self.height == 0
    }

    /// Sets it as `pass`'s scissor rectangle.
    pub fn scissor(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_scissor_rect(self.x, self.y, self.width, self.height);
    }
}

/// The texels of a buffer of `size` that spheres of radius `r` about `centres`
/// can cover, seen through `view` and `proj` (perspective or orthographic):
/// each sphere is drawn as the disk at its front facing the eye (shaders/
/// splat.wgsl, particles.wgsl), whose bounding square is projected; one texel
/// wider on every side. The whole buffer where a sphere reaches the eye's plane
/// (a rasteriser clips it there rather than skipping it).
pub fn covered_rect(
    centres: &[[f32; 3]],
    r: f32,
    view: Mat4,
    proj: Mat4,
    size: (u32, u32),
) -> Rect {
    let (w, h) = (size.0 as f32, size.1 as f32);
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for c in centres {
        let e = view.transform_point3(Vec3::from(*c));
        for (dx, dy) in [(-r, -r), (r, r)] {
            let clip = proj * Vec4::new(e.x + dx, e.y + dy, e.z + r, 1.0);
            if clip.w <= 1e-4 {
                return Rect::whole(size);
            }
            let texel = Vec3::new(
                (clip.x / clip.w * 0.5 + 0.5) * w,
                (0.5 - clip.y / clip.w * 0.5) * h,
                0.0,
            );
            lo = lo.min(texel);
            hi = hi.max(texel);
        }
    }
    if centres.is_empty() {
        return Rect {
            x: 0,
            y: 0,
            width: 0,
            height: 0,
        };
    }
    let x0 = (lo.x.floor() - 1.0).clamp(0.0, w) as u32;
    let y0 = (lo.y.floor() - 1.0).clamp(0.0, h) as u32;
    let x1 = (hi.x.ceil() + 1.0).clamp(0.0, w) as u32;
    let y1 = (hi.y.ceil() + 1.0).clamp(0.0, h) as u32;
    Rect {
        x: x0,
        y: y0,
        width: x1.saturating_sub(x0),
        height: y1.saturating_sub(y0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> (Mat4, Mat4) {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, Vec3::Y);
        let proj = Mat4::perspective_rh(60f32.to_radians(), 2.0, 0.01, 10.0);
        (view, proj)
    }

    #[test]
    fn a_sphere_is_covered_by_its_projected_disk_and_a_texel() {
        let (view, proj) = camera();
        let size = (200, 100);
        // At the target, 2 m away: the disk's front is at 1.9 m, where the
        // 100-texel height spans 2 tan(30 deg) 1.9 m.
        let r = 0.1;
        let rect = covered_rect(&[[0.0, 0.0, 0.0]], r, view, proj, size);
        let px_per_m = 100.0 / (2.0 * 30f32.to_radians().tan() * (2.0 - r));
        let expected = 2.0 * r * px_per_m;
        assert!(
            (rect.height as f32 - expected - 2.0).abs() <= 2.0,
            "{rect:?}, {expected}"
        );
        assert!(
            (rect.width as f32 - expected - 2.0).abs() <= 2.0,
            "{rect:?}, {expected}"
        );
        // Centred.
        let centre = (
            rect.x as f32 + rect.width as f32 / 2.0,
            rect.y as f32 + rect.height as f32 / 2.0,
        );
        assert!(
            (centre.0 - 100.0).abs() <= 1.0 && (centre.1 - 50.0).abs() <= 1.0,
            "{rect:?}"
        );
    }

    #[test]
    fn spheres_off_screen_or_at_the_eye_bound_the_rectangle_to_the_buffer() {
        let (view, proj) = camera();
        let size = (200, 100);
        assert!(covered_rect(&[], 0.1, view, proj, size).is_empty());
        // One sphere far to the left, one on screen: clamped to the buffer.
        let rect = covered_rect(&[[-50.0, 0.0, 0.0], [0.0, 0.0, 0.0]], 0.1, view, proj, size);
        assert_eq!((rect.x, rect.y + rect.height <= 100), (0, true));
        // One reaching the eye's plane: the whole buffer.
        let rect = covered_rect(&[[0.0, 0.0, 1.95], [0.0, 0.0, 0.0]], 0.1, view, proj, size);
        assert_eq!(rect, Rect::whole(size));
    }

    #[test]
    fn an_orthographic_light_covers_the_disk_at_any_depth() {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, Vec3::Z);
        let proj = Mat4::orthographic_rh(-1.0, 1.0, -1.0, 1.0, 0.1, 10.0);
        let size = (100, 100);
        for y in [0.0, 2.0] {
            let rect = covered_rect(&[[0.0, y, 0.0]], 0.1, view, proj, size);
            // 0.2 m of the 2 m square: 10 texels, and one either side.
            assert_eq!((rect.width, rect.height), (12, 12), "{rect:?}");
        }
    }
}
