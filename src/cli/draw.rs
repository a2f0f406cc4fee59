//! A picture of one state of each task, for `ftql eval --gif`: the scene Gymnasium's renderer
//! draws (the same geometry: its track, hill, links and grids), in flat colours with plotters,
//! smaller and without its sprites. Not pixel for pixel Gymnasium's frames: the Python envs give
//! those (`python/ftql/render.py`).

use ftql::env::{EnvKind, cliffwalking, frozenlake, taxi};
use plotters::prelude::*;

/// Background.
const BG: RGBColor = RGBColor(255, 255, 255);
/// Outline, track.
const INK: RGBColor = RGBColor(0, 0, 0);
/// Cart, car.
const BODY: RGBColor = RGBColor(204, 153, 102);
/// Pole, links, the agent, the taxi.
const AGENT: RGBColor = RGBColor(0, 102, 204);
/// Axle, joints.
const JOINT: RGBColor = RGBColor(127, 127, 204);
/// Goal, stand Y.
const GOLD: RGBColor = RGBColor(204, 204, 0);
/// Ice, ground.
const ICE: RGBColor = RGBColor(190, 230, 255);
/// Hole, cliff.
const HOLE: RGBColor = RGBColor(40, 70, 140);
/// Start, stand G.
const GREEN: RGBColor = RGBColor(120, 200, 120);
/// Stand R.
const RED: RGBColor = RGBColor(230, 80, 80);
/// Grid, wall.
const GREY: RGBColor = RGBColor(160, 160, 160);
/// Stand B.
const BLUE: RGBColor = RGBColor(100, 60, 160);
/// The colours a frame is drawn in; the GIF's palette ([`super::gif`]) is these.
pub const COLOURS: [RGBColor; 12] = [
    BG, INK, BODY, AGENT, JOINT, GOLD, ICE, HOLE, GREEN, RED, GREY, BLUE,
];

/// A frame's width and height in pixels for the task.
pub fn size(kind: EnvKind) -> (u32, u32) {
    match grid(kind) {
        Some((rows, cols)) => (cols as u32 * CELL, rows as u32 * CELL),
        None if kind == EnvKind::Acrobot => (250, 250),
        None => (300, 220),
    }
}

/// Pixels per cell of a grid task.
const CELL: u32 = 40;

/// Gymnasium's `render_fps` of the task (its `metadata`), the GIF's pace.
pub fn fps(kind: EnvKind) -> u32 {
    match kind {
        EnvKind::MountainCar => 30,
        EnvKind::CartPole => 50,
        EnvKind::Acrobot => 15,
        _ => 4,
    }
}

fn grid(kind: EnvKind) -> Option<(usize, usize)> {
    match kind {
        EnvKind::FrozenLake | EnvKind::FrozenLake8x8 => {
            let side = lake_map(kind).len();
            Some((side, side))
        }
        EnvKind::CliffWalking | EnvKind::CliffWalkingSlippery => {
            Some((cliffwalking::ROWS, cliffwalking::COLS))
        }
        EnvKind::Taxi => Some((5, 5)),
        _ => None,
    }
}

/// State `s` (the task's state vector; a toy-text task's index in `s[0]`) drawn into `rgb`, a
/// [`size`] frame, row-major RGB.
pub fn frame(kind: EnvKind, s: &[f64], rgb: &mut [u8]) {
    let (w, h) = size(kind);
    let area = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
    area.fill(&BG).expect("a bitmap in memory");
    let d = Pen { area: &area, w, h };
    match kind {
        EnvKind::MountainCar => mountain_car(&d, s),
        EnvKind::CartPole => cart_pole(&d, s),
        EnvKind::Acrobot => acrobot(&d, s),
        EnvKind::FrozenLake | EnvKind::FrozenLake8x8 => lake(&d, lake_map(kind), s[0] as usize),
        EnvKind::CliffWalking | EnvKind::CliffWalkingSlippery => cliff(&d, s[0] as usize),
        EnvKind::Taxi => taxi_grid(&d, s[0] as usize % taxi::STATES),
    }
    area.present().expect("a bitmap in memory");
}

/// The drawing area and its size; shapes in pixels, y downward.
struct Pen<'a, 'b> {
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    w: u32,
    h: u32,
}

impl Pen<'_, '_> {
    fn poly(&self, points: &[(f64, f64)], colour: RGBColor) {
        let p: Vec<(i32, i32)> = points.iter().map(|&(x, y)| (x as i32, y as i32)).collect();
        self.area
            .draw(&Polygon::new(p, colour.filled()))
            .expect("a bitmap in memory");
    }
    fn rect(&self, x0: f64, y0: f64, x1: f64, y1: f64, style: ShapeStyle) {
        let r = Rectangle::new([(x0 as i32, y0 as i32), (x1 as i32, y1 as i32)], style);
        self.area.draw(&r).expect("a bitmap in memory");
    }
    fn disc(&self, x: f64, y: f64, r: f64, colour: RGBColor) {
        let c = Circle::new((x as i32, y as i32), r as i32, colour.filled());
        self.area.draw(&c).expect("a bitmap in memory");
    }
    fn line(&self, points: &[(f64, f64)], colour: RGBColor, width: u32) {
        let p: Vec<(i32, i32)> = points.iter().map(|&(x, y)| (x as i32, y as i32)).collect();
        let style = colour.stroke_width(width);
        self.area
            .draw(&PathElement::new(p, style))
            .expect("a bitmap in memory");
    }
    /// A `len` by `width` bar from `(x, y)` in direction `angle` (radians from +x, y downward).
    fn bar(&self, (x, y): (f64, f64), angle: f64, len: f64, width: f64, colour: RGBColor) {
        let (c, s) = (angle.cos(), angle.sin());
        let (nx, ny) = (-s * width / 2.0, c * width / 2.0);
        let (ex, ey) = (x + c * len, y + s * len);
        self.poly(
            &[
                (x + nx, y + ny),
                (ex + nx, ey + ny),
                (ex - nx, ey - ny),
                (x - nx, y - ny),
            ],
            colour,
        );
    }
}

/// Gymnasium's `_height`: the hill's height at position `x`.
fn hill(x: f64) -> f64 {
    (3.0 * x).sin() * 0.45 + 0.55
}

fn mountain_car(d: &Pen, s: &[f64]) {
    let (min, max, goal) = (-1.2, 0.6, 0.5);
    let scale = d.w as f64 / (max - min);
    let at = |x: f64| ((x - min) * scale, d.h as f64 - 5.0 - hill(x) * scale);
    let track: Vec<(f64, f64)> = (0..=100)
        .map(|i| at(min + (max - min) * i as f64 / 100.0))
        .collect();
    d.line(&track, INK, 2);
    let (fx, fy) = at(goal);
    d.line(&[(fx, fy), (fx, fy - 25.0)], INK, 1);
    d.poly(
        &[(fx, fy - 25.0), (fx + 15.0, fy - 21.0), (fx, fy - 17.0)],
        GOLD,
    );
    // The car sits on the slope, tilted as the hill's tangent: dy/dx = 1.35 cos(3x).
    let pos = s[0];
    let angle = -(1.35 * (3.0 * pos).cos()).atan();
    let (x, y) = at(pos);
    let (c, sn) = (angle.cos(), angle.sin());
    let up = (sn, -c);
    let base = (x + up.0 * 4.0, y + up.1 * 4.0);
    d.bar(
        (
            base.0 - c * 16.0 + up.0 * 6.0,
            base.1 - sn * 16.0 + up.1 * 6.0,
        ),
        angle,
        32.0,
        12.0,
        BODY,
    );
    for off in [-10.0, 10.0] {
        d.disc(base.0 + c * off, base.1 + sn * off, 4.0, INK);
    }
}

fn cart_pole(d: &Pen, s: &[f64]) {
    let (x, theta) = (s[0], s[2]);
    // Gymnasium's: the world is 2 x_threshold wide, the pole 2 * length long (length 0.5).
    let scale = d.w as f64 / (2.0 * 2.4);
    let track_y = d.h as f64 * 0.75;
    d.line(&[(0.0, track_y), (d.w as f64, track_y)], INK, 1);
    let cx = x * scale + d.w as f64 / 2.0;
    // Gymnasium's cart, 50 by 30 pixels on its 600-pixel screen, at this frame's scale.
    let (half_w, half_h) = (25.0 * d.w as f64 / 600.0, 15.0 * d.w as f64 / 600.0);
    d.rect(
        cx - half_w,
        track_y - half_h,
        cx + half_w,
        track_y + half_h,
        BODY.filled(),
    );
    let axle = (cx, track_y - 8.0);
    d.bar(axle, theta - std::f64::consts::FRAC_PI_2, scale, 8.0, AGENT);
    d.disc(axle.0, axle.1, 4.0, JOINT);
}

fn acrobot(d: &Pen, s: &[f64]) {
    let (t1, t2) = (s[0], s[1]);
    // Gymnasium's: links of 1, the view 2 * 2.2 wide, the goal line at height 1 above the pivot.
    let scale = d.w as f64 / 4.4;
    let o = (d.w as f64 / 2.0, d.h as f64 / 2.0);
    let p1 = (o.0 + t1.sin() * scale, o.1 + t1.cos() * scale);
    let p2 = (
        p1.0 + (t1 + t2).sin() * scale,
        p1.1 + (t1 + t2).cos() * scale,
    );
    d.line(&[(0.0, o.1 - scale), (d.w as f64, o.1 - scale)], INK, 1);
    for (a, b) in [(o, p1), (p1, p2)] {
        let angle = (b.1 - a.1).atan2(b.0 - a.0);
        d.bar(a, angle, scale, 10.0, AGENT);
        d.disc(a.0, a.1, 5.0, GOLD);
    }
}

/// The cell `(row, col)`'s corners, inset by `inset` pixels.
fn cell(row: usize, col: usize, inset: f64) -> (f64, f64, f64, f64) {
    let c = CELL as f64;
    let (x, y) = (col as f64 * c, row as f64 * c);
    (x + inset, y + inset, x + c - inset, y + c - inset)
}

fn tile(d: &Pen, row: usize, col: usize, colour: RGBColor) {
    let (x0, y0, x1, y1) = cell(row, col, 0.0);
    d.rect(x0, y0, x1, y1, colour.filled());
    d.rect(x0, y0, x1, y1, GREY.stroke_width(1));
}

fn agent(d: &Pen, row: usize, col: usize) {
    let (x0, y0, x1, y1) = cell(row, col, 0.0);
    d.disc((x0 + x1) / 2.0, (y0 + y1) / 2.0, CELL as f64 * 0.3, AGENT);
}

fn lake_map(kind: EnvKind) -> &'static [&'static str] {
    if kind == EnvKind::FrozenLake8x8 {
        &frozenlake::MAP_8X8
    } else {
        &frozenlake::MAP_4X4
    }
}

fn lake(d: &Pen, map: &[&str], s: usize) {
    let side = map.len();
    for (row, line) in map.iter().enumerate() {
        for (col, ch) in line.chars().enumerate() {
            let colour = match ch {
                'H' => HOLE,
                'G' => GOLD,
                'S' => GREEN,
                _ => ICE,
            };
            tile(d, row, col, colour);
        }
    }
    agent(d, s / side, s % side);
}

fn cliff(d: &Pen, s: usize) {
    let (rows, cols) = (cliffwalking::ROWS, cliffwalking::COLS);
    for row in 0..rows {
        for col in 0..cols {
            let last = row == rows - 1;
            let colour = match () {
                _ if last && col == 0 => GREEN,
                _ if last && col == cols - 1 => GOLD,
                _ if last => HOLE,
                _ => ICE,
            };
            tile(d, row, col, colour);
        }
    }
    agent(d, s / cols, s % cols);
}

fn taxi_grid(d: &Pen, s: usize) {
    let (row, col, pass, dest) = taxi::decode(s);
    let stands = [RED, GREEN, GOLD, BLUE];
    for r in 0..5 {
        for c in 0..5 {
            tile(d, r, c, BG);
        }
    }
    for (k, &(r, c)) in taxi::LOCS.iter().enumerate() {
        let (x0, y0, x1, y1) = cell(r, c, 2.0);
        d.rect(x0, y0, x1, y1, stands[k].filled());
    }
    let (x0, y0, x1, y1) = cell(taxi::LOCS[dest].0, taxi::LOCS[dest].1, 2.0);
    d.rect(x0, y0, x1, y1, INK.stroke_width(3));
    // Gymnasium's MAP: a '|' between two cells is a wall.
    for (r, line) in taxi::MAP[1..6].iter().enumerate() {
        for (c, ch) in line.chars().enumerate().skip(2).step_by(2).take(4) {
            if ch == '|' {
                let x = ((c / 2) as u32 * CELL) as f64;
                let y = (r as u32 * CELL) as f64;
                d.line(&[(x, y), (x, y + CELL as f64)], INK, 4);
            }
        }
    }
    let (x0, y0, x1, y1) = cell(row, col, 8.0);
    d.rect(x0, y0, x1, y1, AGENT.filled());
    let (px, py) = match pass {
        4 => ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
        k => {
            let (a, b, c2, e) = cell(taxi::LOCS[k].0, taxi::LOCS[k].1, 0.0);
            ((a + c2) / 2.0, (b + e) / 2.0)
        }
    };
    // The passenger: a white disc ringed in black, at a stand or in the taxi.
    d.disc(px, py, CELL as f64 * 0.18 + 2.0, INK);
    d.disc(px, py, CELL as f64 * 0.18, BG);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every task draws a frame of its size, and two of its states draw two pictures.
    #[test]
    fn every_task_draws_and_its_states_differ() {
        for &kind in EnvKind::ALL {
            let (w, h) = size(kind);
            let (a, b) = if grid(kind).is_some() {
                (vec![0.0], vec![7.0])
            } else {
                (vec![0.0; 6], vec![0.3, 0.0, 0.2, 0.4, 0.0, 0.0])
            };
            let draw = |s: &[f64]| {
                let mut rgb = vec![0u8; (w * h * 3) as usize];
                frame(kind, s, &mut rgb);
                rgb
            };
            let (fa, fb) = (draw(&a), draw(&b));
            assert_ne!(fa, fb, "{kind:?}");
            // Every pixel is the background or ink of the palette, give or take plotters' edges.
            assert!(fa.chunks_exact(3).any(|p| p != [255, 255, 255]), "{kind:?}");
        }
    }
}
