// certify report, PDF. The view of certify/report/model.py arrives as JSON in sys.inputs.report:
// user text is only ever data (placed as strings), never parsed as typst markup.
#let data = json(bytes(sys.inputs.report))
#let system = data.system

#let palette = (
  verified: (fg: rgb("#1a7f37"), bg: rgb("#dafbe1")),
  rejected: (fg: rgb("#cf222e"), bg: rgb("#ffebe9")),
  inconclusive: (fg: rgb("#9a6700"), bg: rgb("#fff8c5")),
  unknown: (fg: rgb("#59636e"), bg: rgb("#eff2f5")),
)
#let ink = rgb("#1f2328")
#let muted = rgb("#59636e")
#let rule = rgb("#d1d9e0")
#let soft = rgb("#f6f8fa")

#set document(title: system.title, author: "certify", date: none)
#set page(
  paper: "a4",
  margin: (x: 18mm, top: 18mm, bottom: 20mm),
  footer: context {
    set text(size: 7.5pt, fill: muted)
    grid(columns: (1fr, auto), system.name + " — certify report",
      counter(page).display("1 / 1", both: true))
  },
)
#set text(font: "Libertinus Serif", size: 10pt, hyphenate: false, lang: "en", fill: ink)
#set par(justify: false, leading: 0.55em)
#set table(inset: (x: 5pt, y: 3.5pt))
#show heading.where(level: 1): it => block(above: 1.4em, below: 0.7em, width: 100%,
  stroke: (bottom: 0.6pt + rule), inset: (bottom: 3pt), text(size: 13pt, it.body))
#show heading.where(level: 3): it => block(above: 1em, below: 0.45em, sticky: true,
  text(size: 7.5pt, fill: muted, weight: "bold", tracking: 0.06em, upper(it.body)))

#let mono(s) = text(font: "DejaVu Sans Mono", size: 0.85em, s)
#let nothing(s: "none") = text(fill: muted, style: "italic", s)

#let badge(verdict, class, big: false) = {
  let c = palette.at(class)
  box(
    fill: c.bg, stroke: (if big { 1.5pt } else { 0.6pt }) + c.fg, radius: if big { 5pt } else { 8pt },
    inset: if big { (x: 12pt, y: 7pt) } else { (x: 5pt, y: 2pt) }, baseline: if big { 0pt } else { 2pt },
    text(fill: c.fg, weight: "bold", size: if big { 15pt } else { 7pt }, tracking: 0.04em, upper(verdict)),
  )
}

// Expression segments: {"text": s} or {"sup": [segments]}.
#let expr(segs) = segs.map(s => if "sup" in s { super(expr(s.sup)) } else { s.text }).join()
#let assignments(pairs) = if pairs.len() == 0 { nothing() } else {
  pairs.map(((name, segs)) => mono(name + " = " + expr(segs))).join(", ")
}

// Generic values: scalar, matrix, list, mapping, cover (see values.py). Their nesting is bounded by
// values.py (MAX_NESTING), so no recursion here grows with the data.
#let more(n, what: "items") = if n != "0" { nothing(s: " … and " + n + " more " + what + " in the certificate file") }
#let note(s) = text(size: 7.5pt, fill: muted, s)
#let matrix(v) = {
  if v.mode == "exact" or v.mode == "approx" {
    let matrix = math.mat(delim: "[", align: right, column-gap: 1.2em, row-gap: 0.4em,
      ..v.rows.map(r => r.map(mono)))
    let shown = grid(columns: 3, column-gutter: 5pt, align: horizon, inset: (y: 2pt),
      if v.mode == "approx" { "≈" }, math.equation(math.display(matrix)), text(size: 7pt, fill: muted, v.shape))
    // A matrix wider than its cell is scaled down to fit rather than running off the page.
    layout(room => {
      let width = measure(shown).width
      if width <= room.width { shown } else { scale(room.width / width * 100%, reflow: true, shown) }
    })
  } else if v.mode == "rows" {
    stack(spacing: 3pt, ..v.rows.map(r => mono("[" + r.join(", ") + "]")), text(size: 7pt, fill: muted, v.shape))
  }
  if v.note != "" { note(v.note) }
}
#let small-table(head, rows) = table(
  columns: head.len(),
  stroke: (x, y) => (bottom: if y == 0 { 0.6pt + muted } else { 0.4pt + rule }),
  fill: (x, y) => if y == 0 { soft },
  inset: (x: 4pt, y: 2.5pt),
  align: left + horizon,
  table.header(..head.map(h => text(size: 8pt, weight: "bold", h))),
  ..rows.flatten().map(c => text(size: 8pt, c)),
)
#let cover(cv) = grid(
  columns: if cv.svg != "" { (6.2cm, 1fr) } else { (1fr,) }, column-gutter: 10pt, align: top,
  ..if cv.svg != "" { (block(breakable: false, {
    image(bytes(cv.svg), format: "svg", width: 100%)
    align(center, note("the leaves over the box" + if cv.projection != "" { ", " + cv.projection }
      + if cv.ellipse { "; dashed: the certified set" }))
  }),) },
  {
    grid(columns: 2, column-gutter: 8pt, row-gutter: 4pt,
      text(fill: muted, "leaves"), cv.leaves,
      ..cv.kinds.map(((kind, count, colour)) => (
        box(width: 0.7em, height: 0.7em, fill: rgb(colour), radius: 1pt) + h(3pt) + text(fill: muted, kind), count,
      )).flatten(),
      text(fill: muted, "depth"), cv.depth + " bisections at most",
      text(fill: muted, "smallest box"), cv.smallest,
    )
    if cv.coordinates.len() > 0 {
      v(3pt)
      small-table(("coordinate", "range", "halved per leaf"),
        cv.coordinates.map(((n, r, k)) => (mono(n), mono(r), k)))
    }
    v(3pt)
    note("Every box of the tree is in the certificate file; the kernel checked each one.")
  },
)
#let cover-family(cf) = {
  if cf.note != "" { note(cf.note); v(2pt) }
  small-table(("face", "leaves", "depth", "smallest box"), cf.rows.map(((l, n, d, k, sm)) => (l, n, d, sm)))
  more(cf.more, what: "covers (those with fewer leaves)")
  note(cf.count + " covers, " + cf.leaves + " leaves (" + cf.kinds + "). Every box is in the certificate file; "
    + "the kernel checked each one.")
}
#let flat(v) = {
  if v.type == "matrix" { matrix(v) }
  else if v.type == "list" and v.inline {
    mono("[" + v.at("items").map(i => i.text).join(", ") + if v.more != "0" { ", …" } + "]"); more(v.more)
  } else if v.type == "mapping" and v.inline {
    v.rows.map(((k, x)) => k + " " + mono(x.text)).join(", ")
  } else if v.type == "scalar" { mono(v.text) }
  else { nothing(s: "see the certificate file") }
}
#let value(v) = {
  if v.type == "matrix" { matrix(v) }
  else if v.type == "cover" { cover(v) }
  else if v.type == "cover_family" { cover-family(v) }
  else if v.type == "summary" { nothing(s: v.text + ": see the certificate file") }
  else if v.type == "link" { text(fill: muted, v.text) }
  else if v.type == "gram" {
    [monomials ] + mono("[" + v.monomials.map(expr).join(", ") + if v.more != "0" { ", …" } + "]")
    linebreak()
    matrix(v.gram)
  }
  else if v.type == "records" {
    small-table(v.columns, v.rows.map(r => r.map(flat)))
    more(v.more, what: "rows")
  }
  else if v.type == "list" {
    let items = v.at("items")
    if items.len() == 0 { nothing() }
    else if v.inline { mono("[" + items.map(i => i.text).join(", ") + if v.more != "0" { ", …" } + "]"); more(v.more) }
    else { list(..items.map(value)); more(v.more) }
  } else if v.type == "mapping" {
    if v.rows.len() == 0 { nothing() } else if v.inline {
      let rows = if v.at("collapsed", default: "") != "" { v.short } else { v.rows }
      rows.map(((k, x)) => k + " " + mono(x.text)).join(", ")
      more(v.more, what: "entries")
    } else {
      grid(columns: 2, column-gutter: 8pt, row-gutter: 4pt,
        ..v.rows.map(((k, x)) => (text(fill: muted, k), value(x))).flatten())
      more(v.more, what: "entries")
    }
  } else { mono(v.text) }
}

// Plots: cleaned SVG text (svg.py's clean_svg) rendered as an image; the title is typst text.
#let plot-cell(p) = block(breakable: false, width: 100%, {
  if p.ok { image(bytes(p.svg), format: "svg", width: 100%) } else {
    nothing(s: "plot omitted: not an admissible SVG image")
  }
  align(center, text(size: 7.5pt, fill: muted, p.title))
  if p.note != "" { align(center, text(size: 7pt, fill: muted, p.note)) }
})
#let figures(plots, columns: 2) = grid(columns: (1fr,) * columns, column-gutter: 8pt, row-gutter: 8pt,
  ..plots.map(plot-cell))
#let alarm(body) = block(width: 100%, fill: palette.rejected.fg, radius: 3pt, inset: 6pt,
  text(fill: white, weight: "bold", body))

#let kv-table(rows, key-mono: false, head: ()) = table(
  columns: (auto, 1fr),
  stroke: (x, y) => (bottom: 0.4pt + rule),
  align: (left + horizon, left + horizon),
  ..head,
  ..rows.map(((k, v)) => (if key-mono { mono(k) } else { text(fill: muted, k) }, value(v))).flatten(),
)

// ---------------------------------------------------------------- header
#grid(
  columns: (1fr, auto), column-gutter: 14pt, align: (left + top, center + top),
  [
    #text(size: 7.5pt, fill: muted, tracking: 0.08em, "CERTIFY REPORT")
    #v(-2pt)
    #block(text(size: 20pt, weight: "bold", system.title))
    #v(-2pt)
    #text(fill: muted, {
      mono(system.name)
      if system.source != "" { " · " + system.source }
      if system.file != "" { [ · ] + mono(system.file) }
    })
    #v(2pt)
    #text(size: 11.5pt, weight: "bold", data.headline)
  ],
  [
    #badge(data.verdict, data.class, big: true)
    #v(2pt)
    #text(size: 7.5pt, fill: muted, data.summary)
  ],
)
#line(length: 100%, stroke: 1.5pt + ink)
#if data.contradicted.len() > 0 {
  alarm("A simulation found counterexamples to: " + data.contradicted.join(", ") + ".")
}

// ---------------------------------------------------------------- model
= Model
#table(
  columns: (auto, 1fr),
  stroke: (x, y) => (bottom: 0.4pt + rule),
  text(fill: muted, "states"),
  if system.states.len() == 0 { nothing() } else { system.states.map(mono).join(", ") },
  text(fill: muted, "inputs"),
  if system.inputs.len() == 0 { nothing() } else { system.inputs.map(mono).join(", ") },
  text(fill: muted, "parameters"), assignments(system.parameters),
  ..if system.hash != "" { (text(fill: muted, "system hash"), mono(system.hash)) },
)

=== Dynamics
#let where(s) = text(size: 7.5pt, fill: muted, s)
#if system.dynamics.len() == 0 { nothing(s: "no equations") } else {
  block(inset: (left: 8pt), stack(spacing: 6pt, ..system.dynamics.map(e => {
    if e.kind == "newton" {
      mono(e.lhs + " = −(∂h/∂z)⁻¹·h, the Newton step of h = " + expr(e.written))
      [ ]
      where("(newton, " + e.where + "; as the kernel reads it: " + e.rows.map(((l, x)) => x.chars).join(", ")
        + " characters, in the certificate file, system.dynamics)")
    } else if e.expanded.len() > 0 {
      if e.written.len() > 0 {
        mono(e.lhs + " = " + expr(e.written))
        [ ]
        where("(as written, " + e.where + "; with the lets inlined: " + e.expanded.chars
          + " characters, in the certificate file, system.dynamics)")
      } else {
        mono(e.lhs + " = " + expr(e.rhs))
        [ ]
        where("(" + e.expanded.chars + " characters: in full in the certificate file, system.dynamics)")
      }
    } else { mono(e.lhs + " = " + expr(e.rhs)) }
  })))
}

=== Closed loop
#let cl = system.closed_loop
#if cl.laws.len() > 0 {
  block(inset: (left: 8pt), stack(spacing: 6pt, ..cl.laws.map(law => {
    mono(law.input + " = " + expr(law.written))
    [ ]
    where("(feedback" + if law.where != "" { ", " + law.where } + if law.expanded.len() > 0 {
      "; with the lets inlined: " + law.expanded.chars + " characters, in the certificate file, system.feedback"
    } + ")")
  })))
}
#for g in cl.generated {
  [Generated by #mono(g.id) #badge("kernel: " + g.verdict, g.class): u = α(x, v) with the new inputs #mono(g.inputs)]
  if g.extension.len() > 0 {
    [, after the dynamic extension #g.extension.input = ψ with the chain #mono(g.extension.chain)
      (#g.extension.new_input a new input)]
  }
  [. Each coefficient is a sum of the certificate's own terms; the full texts are in the certificate file.]
  let rows = if g.extension.len() > 0 { (g.extension.row,) } else { () } + g.rows
  block(inset: (left: 8pt), stack(spacing: 6pt, ..rows.map(row => {
    mono(row.name + " = " + expr(row.skeleton))
    if row.long {
      [ ]
      where("(" + row.full.chars + " characters: " + row.full.where + ")")
      if row.parts.len() > 0 {
        block(inset: (left: 10pt, top: 2pt), stack(spacing: 3pt, ..row.parts.map(((name, segs, chars, short)) =>
          text(size: 8pt, mono(name + " = " + expr(short))))))
      }
    }
  })))
}
#note(cl.note)
#if system.lets.len() > 0 {
  v(2pt)
  block(inset: (left: 8pt), {
    text(size: 8pt, fill: muted, "The lets these lines use:")
    stack(spacing: 3pt, ..system.lets.map(((name, segs, w)) => text(size: 8pt, mono(name + " = " + expr(segs)) + " " + where("(" + w + ")"))))
  })
}

=== Equilibria
#if system.equilibria.len() == 0 { nothing(s: "none declared") } else {
  table(
    columns: (auto, 1fr, 1fr),
    stroke: (x, y) => (bottom: if y == 0 { 0.6pt + muted } else { 0.4pt + rule }),
    fill: (x, y) => if y == 0 { soft },
    table.header(..("name", "state", "input").map(h => text(weight: "bold", h))),
    ..system.equilibria.map(eq => (mono(eq.name), assignments(eq.state), assignments(eq.input))).flatten(),
  )
}

// ---------------------------------------------------------------- certificates
= Certificates
#if data.certificates.len() == 0 { nothing(s: "No certificates for this system.") }
#for c in data.certificates {
  let colour = palette.at(c.class)
  block(
    width: 100%, breakable: true, radius: 3pt, inset: (left: 10pt, rest: 9pt), above: 10pt, below: 12pt,
    stroke: (left: 3.5pt + colour.fg, rest: 0.5pt + rule),
    {
      block(sticky: true, {
        grid(columns: (1fr, auto), align: (left + horizon, right + horizon),
          mono(c.id) + h(6pt) + text(fill: muted, c.kind),
          badge("kernel: " + c.verdict, c.class))
        v(2pt)
        text(size: 11.5pt, weight: "bold", c.headline)
        if c.theorem != "" or c.citation != "" {
          v(2pt)
          if c.theorem != "" { text(fill: muted, "Theorem: ") + text(weight: "bold", c.theorem) }
          if c.citation != "" { linebreak(); text(size: 8.5pt, fill: muted, "Reference: " + c.citation) }
        }
      })

      heading(level: 3, "Instantiation")
      if c.instantiation.len() == 0 { nothing() } else { kv-table(c.instantiation, key-mono: true) }

      heading(level: 3, "Claims")
      if c.claims.len() == 0 and c.claims_as_instantiated.len() == 0 { nothing() } else {
        let same = if c.claims_as_instantiated.len() > 0 {
          (text(fill: muted, "as instantiated"), c.claims_as_instantiated.map(mono).join(", "))
        } else { () }
        kv-table(c.claims, key-mono: true, head: same)
      }

      heading(level: 3, "Obligations — checked by the kernel")
      if c.obligations.len() == 0 { nothing() } else {
        table(
          columns: (auto, auto, auto, 1fr),
          stroke: (x, y) => (bottom: if y == 0 { 0.6pt + muted } else { 0.4pt + rule }),
          fill: (x, y) => if y == 0 { soft },
          align: left + horizon,
          table.header(..("name", "method", "verdict", "detail").map(h => text(weight: "bold", h))),
          ..c.obligations.map(ob => (mono(ob.name), ob.method, badge(ob.verdict, ob.class),
            text(size: 8.5pt, ob.detail))).flatten(),
        )
      }

      if c.evidence.len() > 0 or c.warnings.len() > 0 {
        v(6pt)
        block(width: 100%, fill: soft, radius: 3pt, inset: 8pt,
          stroke: (paint: muted, thickness: 0.5pt, dash: "dashed"), {
            text(size: 7.5pt, fill: muted, weight: "bold", tracking: 0.06em,
              upper("Evidence — observed, not proved"))
            if c.evidence.len() > 0 { kv-table(c.evidence) }
            if c.warnings.len() > 0 {
              text(weight: "bold", "warnings")
              list(..c.warnings)
            }
          })
      }

      if c.simulation != none or c.plots.len() > 0 {
        let sim = c.simulation
        let contradicted = sim != none and sim.contradicts
        let red = palette.rejected.fg
        v(6pt)
        block(width: 100%, radius: 3pt, inset: 8pt,
          stroke: if contradicted { 1.2pt + red } else { (paint: muted, thickness: 0.5pt, dash: "dashed") }, {
            text(size: 7.5pt, fill: muted, weight: "bold", tracking: 0.06em,
              upper("Simulation — evidence, not proof"))
            if sim != none and sim.skipped != "" {
              linebreak()
              text(fill: muted, "Not simulated: " + sim.skipped + ".")
            } else if sim != none {
              if sim.alarm {
                alarm("The kernel verified this certificate, yet a simulation contradicts it. "
                  + "One of them is wrong: this is a bug to report.")
              }
              if sim.rows.len() > 0 {
                // tables (a track's metrics, the controllers) at the full width, below the two columns
                let narrow = sim.rows.filter(((k, x)) => x.type != "records")
                let half = calc.ceil(narrow.len() / 2)
                grid(columns: (1fr, 1fr), column-gutter: 10pt,
                  kv-table(narrow.slice(0, half)), kv-table(narrow.slice(half)))
                for (k, x) in sim.rows.filter(((k, x)) => x.type == "records") {
                  block(breakable: true, above: 6pt, [#text(fill: muted, k) #value(x)])
                }
              }
              if sim.counterexamples.len() > 0 {
                v(4pt)
                text(weight: "bold", fill: red,
                  sim.count + if sim.count == "1" { " counterexample" } else { " counterexamples" })
                table(
                  columns: (auto, auto, auto, 1fr),
                  stroke: (x, y) => (bottom: if y == 0 { 0.6pt + muted } else { 0.4pt + rule }),
                  fill: (x, y) => if y == 0 { soft },
                  align: left + horizon,
                  table.header(..("sample", "x0", "t", "reason").map(h => text(weight: "bold", h))),
                  ..sim.counterexamples.map(ce => (ce.index, mono(ce.x0), ce.t, ce.reason)
                    .map(x => text(size: 8.5pt, fill: red, x))).flatten(),
                )
                if sim.more != "0" { nothing(s: "and " + sim.more + " more") }
              } else if sim.contradicts {
                alarm("The simulation reports a contradiction.")
              } else {
                text(fill: palette.verified.fg, "No counterexample"
                  + if sim.samples != "" { " in " + sim.samples + " sampled trajectories" } + ".")
              }
              if sim.warnings.len() > 0 { list(..sim.warnings) }
            }
            if c.plots.len() > 0 { v(4pt); figures(c.plots, columns: 3) }
          })
      }

      if c.trusted != "" or c.checked != "" {
        v(6pt)
        block(width: 100%, inset: (left: 8pt, y: 5pt), stroke: (left: 1.5pt + ink), fill: soft, {
          if c.trusted != "" { [#text(weight: "bold", "Trusted, not checked:") #c.trusted] }
          if c.trusted != "" and c.checked != "" { parbreak() }
          if c.checked != "" { [#text(weight: "bold", "Checked by the kernel:") #c.checked] }
        })
      }
    },
  )
}

// ---------------------------------------------------------------- scenarios
#if data.scenarios.len() > 0 {
  heading(level: 1, "Scenarios — simulated, not proved")
  figures(data.scenarios)
}

// ---------------------------------------------------------------- provenance
= Provenance
#if data.provenance.len() == 0 { nothing(s: "none recorded") } else {
  table(
    columns: (auto, 1fr),
    stroke: (x, y) => (bottom: 0.4pt + rule),
    ..data.provenance.map(((k, v)) => (text(fill: muted, k), value(v))).flatten(),
  )
}
#v(1fr)
#text(size: 7.5pt, fill: muted, "Generated by certify " + data.version
  + ". Verdicts come from the trusted kernel; evidence is numerical observation only.")
