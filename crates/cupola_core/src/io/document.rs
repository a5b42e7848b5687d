//! A printable document as PDF: headings, paragraphs and figures (an image with its caption)
//! flowed over A4 portrait pages with a running title and page numbers, for a commission's
//! file (`cupola report` writes its report so, beside the HTML).
//!
//! Text is set in the bundled DejaVu Sans, embedded ([`super::pdf`]), wrapped at word breaks
//! to the column (a word longer than the column is broken where it must); a figure is never
//! split from its caption, and figures flow two to a row. Images are embedded at their own
//! resolution, lossless (Flate).
//!
//! Limits: one column, no hyphenation, no tables; a heading may end a page when the block
//! after it does not fit.

use super::pdf::{self, PT_PER_MM, Paper, Type, deflate, text};
use glam::DVec2;
use pdf_writer::{Content, Name, Pdf, Ref, TextStr};

/// A document: its title (on the first page, and over every page) and its blocks in order.
#[derive(Clone, Debug, Default)]
pub struct Document {
    pub title: String,
    pub blocks: Vec<Block>,
}

#[derive(Clone, Debug)]
pub enum Block {
    /// A section's heading.
    Heading(String),
    /// A heading within a section.
    Subheading(String),
    /// A paragraph of body text.
    Paragraph(String),
    /// A paragraph in small grey type (a place, a note on method).
    Aside(String),
    /// Figures side by side, two to a row.
    Figures(Vec<Figure>),
}

/// An image and its caption.
#[derive(Clone, Debug)]
pub struct Figure {
    pub image: image::RgbImage,
    pub caption: String,
}

const MARGIN_MM: f64 = 18.0;
const BODY_PT: f64 = 10.0;
const ASIDE_PT: f64 = 8.5;
const HEADING_PT: f64 = 14.0;
const SUBHEADING_PT: f64 = 11.5;
const TITLE_PT: f64 = 20.0;
const CAPTION_PT: f64 = 8.0;
const LEADING: f64 = 1.35;
const GUTTER_MM: f64 = 6.0;

/// `s` wrapped into lines no wider than `width_mm` at `size` points.
pub fn wrap(s: &str, size: f64, width_mm: f64) -> Vec<String> {
    let fits = |t: &str| Type::width(t, size) / PT_PER_MM <= width_mm;
    let mut lines = Vec::new();
    for para in s.split('\n') {
        let mut line = String::new();
        for word in para.split_whitespace() {
            let tried = if line.is_empty() {
                word.to_owned()
            } else {
                format!("{line} {word}")
            };
            if fits(&tried) {
                line = tried;
                continue;
            }
            if !line.is_empty() {
                lines.push(std::mem::take(&mut line));
            }
            // A word wider than the column, broken where it must be.
            let mut rest = word;
            while !fits(rest) {
                let mut cut = rest.len();
                while cut > 1 && !fits(&rest[..cut]) {
                    cut = rest[..cut - 1]
                        .char_indices()
                        .last()
                        .map_or(1, |(i, c)| i + c.len_utf8());
                }
                let cut = cut.max(rest.chars().next().map_or(1, char::len_utf8));
                lines.push(rest[..cut].to_owned());
                rest = &rest[cut..];
            }
            line = rest.to_owned();
        }
        if !line.is_empty() || para.trim().is_empty() {
            lines.push(line);
        }
    }
    lines
}

/// What is drawn on one page.
struct Page {
    content: Content,
    /// The images drawn on it, by their index in the document's images.
    images: Vec<usize>,
}

impl Default for Page {
    fn default() -> Page {
        Page {
            content: Content::new(),
            images: Vec::new(),
        }
    }
}

/// The pages as they are laid out, and where the next line goes.
struct Layout {
    pages: Vec<Page>,
    /// The baseline region's top, millimetres from the page's foot.
    y: f64,
    ty: Type,
    column: f64,
    top: f64,
    bottom: f64,
}

impl Layout {
    /// Starts a new page when `height` does not fit below the cursor.
    fn room(&mut self, height: f64) {
        if self.y - height < self.bottom && self.y < self.top - 1e-6 {
            self.pages.push(Page::default());
            self.y = self.top;
        }
    }

    fn page(&mut self) -> &mut Page {
        self.pages.last_mut().expect("a page")
    }

    /// `s` wrapped to the column at `size` points in `grey`.
    fn lines(&mut self, s: &str, size: f64, grey: f32) {
        let step = size * LEADING / PT_PER_MM;
        for line in wrap(s, size, self.column) {
            self.room(step);
            self.y -= step;
            let at = DVec2::new(MARGIN_MM, self.y + 0.25 * step);
            let page = self.pages.last_mut().expect("a page");
            page.content.set_fill_gray(grey);
            text(
                &mut page.content,
                &mut self.ty,
                at,
                DVec2::X,
                &line,
                size,
                pdf::Align::Left,
            );
        }
    }
}

/// Lays out and writes `doc` as a PDF.
pub fn document_pdf(doc: &Document) -> Vec<u8> {
    let paper = Paper::A4.size_mm();
    let mut l = Layout {
        pages: vec![Page::default()],
        y: paper.y - MARGIN_MM,
        ty: Type::default(),
        column: paper.x - 2.0 * MARGIN_MM,
        top: paper.y - MARGIN_MM,
        bottom: MARGIN_MM + 8.0,
    };
    let mut images: Vec<&image::RgbImage> = Vec::new();
    l.lines(&doc.title, TITLE_PT, 0.0);
    l.y -= 4.0;
    for block in &doc.blocks {
        match block {
            Block::Heading(s) => {
                l.y -= 5.0;
                // With room for two lines after it, or on the next page.
                l.room(3.0 * HEADING_PT * LEADING / PT_PER_MM);
                l.lines(s, HEADING_PT, 0.15);
                l.y -= 1.5;
            }
            Block::Subheading(s) => {
                l.y -= 2.0;
                l.room(3.0 * SUBHEADING_PT * LEADING / PT_PER_MM);
                l.lines(s, SUBHEADING_PT, 0.15);
                l.y -= 1.0;
            }
            Block::Paragraph(s) => {
                l.lines(s, BODY_PT, 0.1);
                l.y -= 2.0;
            }
            Block::Aside(s) => {
                l.lines(s, ASIDE_PT, 0.4);
                l.y -= 1.5;
            }
            Block::Figures(figures) => {
                let w = (l.column - GUTTER_MM) / 2.0;
                let height =
                    |f: &Figure| w * f.image.height() as f64 / f.image.width().max(1) as f64;
                let step = CAPTION_PT * LEADING / PT_PER_MM;
                for row in figures.chunks(2) {
                    let captions: Vec<Vec<String>> = row
                        .iter()
                        .map(|f| wrap(&f.caption, CAPTION_PT, w))
                        .collect();
                    let image_h = row.iter().map(height).fold(0.0, f64::max);
                    let caption_h = captions.iter().map(Vec::len).max().unwrap_or(0) as f64 * step;
                    l.room(image_h + caption_h + 3.0);
                    let y = l.y;
                    for (k, (f, lines)) in row.iter().zip(&captions).enumerate() {
                        let x = MARGIN_MM + k as f64 * (w + GUTTER_MM);
                        let (lo, size) = (DVec2::new(x, y - height(f)), DVec2::new(w, height(f)));
                        let name = format!("Im{}", images.len());
                        let index = images.len();
                        images.push(&f.image);
                        let page = l.page();
                        pdf::image(&mut page.content, Name(name.as_bytes()), lo, size);
                        page.content.set_line_width(0.3);
                        page.content.set_stroke_gray(0.6);
                        pdf::rect(&mut page.content, lo, size);
                        page.content.stroke();
                        page.images.push(index);
                        page.content.set_fill_gray(0.2);
                        let Layout { pages, ty, .. } = &mut l;
                        let content = &mut pages.last_mut().expect("a page").content;
                        for (j, line) in lines.iter().enumerate() {
                            let at = DVec2::new(x, y - image_h - 1.0 - (j as f64 + 0.8) * step);
                            text(
                                content,
                                ty,
                                at,
                                DVec2::X,
                                line,
                                CAPTION_PT,
                                pdf::Align::Left,
                            );
                        }
                    }
                    l.y -= image_h + caption_h + 4.0;
                }
            }
        }
    }
    // Running title and page numbers.
    let n = l.pages.len();
    let Layout { pages, ty, .. } = &mut l;
    for (k, page) in pages.iter_mut().enumerate() {
        page.content.set_fill_gray(0.45);
        let foot = MARGIN_MM - 6.0;
        let number = format!("{} / {n}", k + 1);
        let c = &mut page.content;
        text(
            c,
            ty,
            DVec2::new(MARGIN_MM, foot),
            DVec2::X,
            &doc.title,
            ASIDE_PT,
            pdf::Align::Left,
        );
        text(
            c,
            ty,
            DVec2::new(paper.x - MARGIN_MM, foot),
            DVec2::X,
            &number,
            ASIDE_PT,
            pdf::Align::Right,
        );
    }
    write(doc, paper, l.pages, &images, &l.ty)
}

fn write(
    doc: &Document,
    paper: DVec2,
    pages: Vec<Page>,
    images: &[&image::RgbImage],
    ty: &Type,
) -> Vec<u8> {
    let mut pdf = Pdf::new();
    let mut alloc = super::pdf::refs();
    let (catalog, tree, info) = (alloc(), alloc(), alloc());
    let fonts = [alloc(), alloc(), alloc(), alloc(), alloc()];
    let image_refs: Vec<Ref> = images.iter().map(|_| alloc()).collect();
    let page_refs: Vec<(Ref, Ref)> = pages.iter().map(|_| (alloc(), alloc())).collect();
    for (img, r) in images.iter().zip(&image_refs) {
        let bytes = deflate(img.as_raw());
        pdf::image_xobject(&mut pdf, *r, img.dimensions(), &bytes, true);
    }
    for (page, (page_ref, stream)) in pages.into_iter().zip(&page_refs) {
        let names: Vec<String> = page.images.iter().map(|i| format!("Im{i}")).collect();
        let drawn: Vec<(Name, Ref)> = names
            .iter()
            .zip(&page.images)
            .map(|(name, i)| (Name(name.as_bytes()), image_refs[*i]))
            .collect();
        pdf::page(
            &mut pdf,
            [*page_ref, *stream],
            tree,
            paper,
            page.content,
            fonts[0],
            &drawn,
        );
    }
    ty.write(&mut pdf, fonts);
    pdf.pages(tree)
        .kids(page_refs.iter().map(|(p, _)| *p))
        .count(page_refs.len() as i32);
    pdf.catalog(catalog).pages(tree);
    pdf.document_info(info)
        .title(TextStr(&doc.title))
        .producer(TextStr("Cupola"));
    pdf.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_wrap_within_the_column_and_keep_every_word() {
        let long = "x".repeat(80);
        let s = format!("The broken edge runs along the joints of the voussoirs; {long} end");
        let lines = wrap(&s, BODY_PT, 40.0);
        assert!(lines.len() > 3, "{lines:?}");
        for l in &lines {
            assert!(Type::width(l, BODY_PT) / PT_PER_MM <= 40.0 + 1e-9, "{l}");
        }
        let joined: String = lines.concat();
        let want: String = s.split_whitespace().collect();
        assert_eq!(joined.replace(' ', ""), want);
    }

    #[test]
    fn a_long_document_flows_over_pages_with_its_images() {
        let figure = Figure {
            image: image::RgbImage::from_pixel(64, 36, image::Rgb([200, 40, 30])),
            caption: "Today".into(),
        };
        let mut blocks = Vec::new();
        for i in 0..6 {
            blocks.push(Block::Heading(format!("{i}. A hotspot")));
            blocks.push(Block::Paragraph("word ".repeat(200)));
            blocks.push(Block::Figures(vec![figure.clone(); 3]));
        }
        let doc = Document {
            title: "A report".into(),
            blocks,
        };
        let bytes = document_pdf(&doc);
        let text = String::from_utf8_lossy(&bytes);
        let pages = text.matches("/Type /Page\n").count() + text.matches("/Type /Page/").count();
        assert!(text.starts_with("%PDF-"));
        assert!(text.matches("/Subtype /Image").count() == 18, "images");
        assert!(
            pages >= 3 || text.matches("/MediaBox").count() >= 3,
            "{pages} pages"
        );
    }
}
