// Page layout of the dither design document. reports/build.py writes the body.

#let report(title: "", subtitle: "", meta: (), draft: none, mark: "INCOMPLETE", body) = {
  set document(title: title)
  set page(
    paper: "a4",
    margin: (x: 2.2cm, top: 2.4cm, bottom: 2.2cm),
    header: context {
      if counter(page).get().first() > 1 [
        #set text(size: 8pt, fill: luma(90))
        #title #h(1fr) #subtitle
        #line(length: 100%, stroke: 0.4pt + luma(160))
      ]
    },
    footer: context [
      #set text(size: 8pt, fill: luma(90))
      #if draft != none [#text(fill: red.darken(20%), weight: "bold")[#draft]]
      #h(1fr) page #counter(page).display() of #counter(page).final().first()
    ],
    background: if draft != none {
      rotate(-35deg, text(size: 60pt, fill: red.lighten(80%), weight: "bold", mark))
    },
  )
  set text(font: ("Libertinus Serif", "New Computer Modern", "DejaVu Serif"), size: 10.5pt,
           lang: "en")
  show math.equation: set text(font: ("New Computer Modern Math", "DejaVu Math TeX Gyre"))
  set par(justify: true, leading: 0.62em)
  set heading(numbering: "1.1")
  show heading.where(level: 1): it => {
    v(0.8em)
    text(size: 14pt, weight: "bold", it)
    v(0.3em)
  }
  show heading.where(level: 2): it => {
    v(0.4em)
    text(size: 11.5pt, weight: "bold", it)
    v(0.15em)
  }
  show figure.caption: set text(size: 9pt)
  show figure: set block(breakable: false)
  set table(stroke: (x, y) => (
    top: if y == 0 { 0.8pt } else if y == 1 { 0.5pt } else { 0pt },
    bottom: 0.8pt,
  ), inset: (x: 5pt, y: 3.5pt))
  show table: set text(size: 9pt)
  show table: set par(justify: false)
  show table.cell.where(y: 0): set text(weight: "bold")

  // title block
  align(center)[
    #text(size: 18pt, weight: "bold", title) \
    #v(0.2em)
    #text(size: 12pt, subtitle)
  ]
  v(0.4em)
  if meta.len() > 0 {
    align(center, text(size: 8.5pt, fill: luma(60), meta.join([ #sym.bullet ])))
  }
  if draft != none {
    v(0.5em)
    block(fill: red.lighten(85%), inset: 8pt, width: 100%, stroke: 0.6pt + red)[
      *Not a final design document.* #draft
    ]
  }
  v(0.4em)
  block(width: 55%, inset: (x: 4pt), text(size: 9pt,
    outline(title: none, depth: 1, indent: 0pt)))
  v(0.4em)
  body
}

// A key number of the summary, set off from the text.
#let keybox(body) = block(
  fill: luma(245), stroke: 0.5pt + luma(180), inset: 8pt, radius: 2pt, width: 100%, body)
