//! The FMU icon `model.png` (FMI 2.0 section 2.3, FMI 3.0 section 2.5: an optional image in
//! the archive's root), drawn here with plotters instead of being a checked-in blob: the
//! side view of a wedge-shaped hypersonic vehicle above the damped oscillation of its first
//! elastic mode, on a background shaded from cold (blue) to hot (red), the temperature range
//! the controller is scheduled on. No text (no font needed); deterministic.

use std::path::Path;

use plotters::prelude::*;

use crate::error::{Error, Result};

/// Width and height of the icon in pixels.
pub const ICON_SIZE: u32 = 128;

/// The icon as PNG bytes. plotters encodes PNGs into files only, so the image goes through
/// a file in `scratch_dir` (removed afterwards).
pub fn model_png(scratch_dir: &Path) -> Result<Vec<u8>> {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let path = scratch_dir.join(format!(".hyperlpv-icon-{}-{nanos}.png", std::process::id()));
    let io = |e: &dyn std::fmt::Display| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    draw(&path).map_err(|e| io(&e))?;
    let bytes = std::fs::read(&path).map_err(|e| io(&e));
    let _ = std::fs::remove_file(&path);
    bytes
}

fn draw(path: &Path) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let n = ICON_SIZE as i32;
    let root = BitMapBackend::new(path, (ICON_SIZE, ICON_SIZE)).into_drawing_area();
    // background: cold (left) to hot (right), T in [0, 5000] degF
    for x in 0..n {
        let s = f64::from(x) / f64::from(n - 1);
        let c = RGBColor(
            (40.0 + 150.0 * s) as u8,
            (60.0 - 20.0 * s) as u8,
            (150.0 - 110.0 * s) as u8,
        );
        root.draw(&Rectangle::new([(x, 0), (x + 1, n)], c.filled()))?;
    }
    // the vehicle: a long wedge with a flat aft body and the elevon at the tail
    let body = [(10, 52), (116, 40), (116, 58), (10, 56)];
    root.draw(&Polygon::new(body.to_vec(), WHITE.filled()))?;
    root.draw(&Polygon::new(
        vec![(108, 58), (122, 58), (116, 64)],
        RGBColor(230, 230, 230).filled(),
    ))?;
    // the first elastic mode: a damped oscillation
    let wave: Vec<(i32, i32)> = (0..=108)
        .map(|k| {
            let t = f64::from(k) / 108.0;
            let y = 92.0 - 22.0 * (-2.5 * t).exp() * (6.0 * std::f64::consts::PI * t).sin();
            (10 + k, y.round() as i32)
        })
        .collect();
    root.draw(&PathElement::new(
        wave,
        ShapeStyle::from(RGBColor(255, 200, 60)).stroke_width(3),
    ))?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_icon_is_a_png_of_the_stated_size() {
        let png = model_png(&std::env::temp_dir()).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR: width and height, big endian, at offsets 16 and 20
        let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((w, h), (ICON_SIZE, ICON_SIZE));
        // deterministic
        assert_eq!(png, model_png(&std::env::temp_dir()).unwrap());
    }
}
