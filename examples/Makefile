# ssk examples: one pattern rule per stage, and targets that reproduce the paper's experiments.
#   make -C examples            # everything (about 10 minutes on 2 cores)
#   make -C examples fractals   # Fig. 11 / Table III: fractal curves on a column scan, conformal vs projection
#   make -C examples table2     # Table II: large drawings on the curved (wooden-style) wall, 5 and 3 base poses
#   make -C examples table4     # Table IV: set cover on the circular, wave and curved walls
#   make -C examples hemisphere # Fig. 13 / §VIII-D: a 7x7 grid on a perturbed hemisphere, and 5 cm model error
#   make -C examples pipe       # stages chained with Unix pipes
#   make -C examples mural      # a 6.4 x 2.0 m skyline on a 10 m wall with a 1 m lift: planned, rendered, part simulated
# Every artifact lands in out/, and a PNG of it beside it.

ROOT   := $(abspath ..)
SSK    ?= $(ROOT)/.venv/bin/ssk
PY     ?= $(ROOT)/.venv/bin/python
OUT    ?= out
ASSETS := $(ROOT)/assets
DRAWING := $(ASSETS)/drawings/ssk_line_drawing.svg
export SSK_CACHE ?= $(abspath $(OUT))/cache

.PHONY: all fractals table2 table4 hemisphere pipe mural clean
.SECONDARY:
.DELETE_ON_ERROR:

all: fractals table2 table4 hemisphere pipe mural

$(OUT):
	mkdir -p $@

# ---- one pattern rule per stage ---------------------------------------------------------
$(OUT)/%.strokes.h5: $(OUT)/%.svg | $(OUT)
	$(SSK) strokes $< -o $@
$(OUT)/%.points.h5: $(OUT)/%.strokes.h5
	$(SSK) sample $< -o $@
$(OUT)/%.surface.h5: $(OUT)/%.ply
	$(SSK) surface $< -o $@
$(OUT)/%.uv.h5: $(OUT)/%.surface.h5
	$(SSK) unwrap $< -o $@
$(OUT)/%.projection.uv.h5: $(OUT)/%.surface.h5
	$(SSK) unwrap $< --method projection -o $@
$(OUT)/%.plan.h5: $(OUT)/%.poses.h5
	$(SSK) cover $< --solver ilp --seed 0 -o $@
$(OUT)/%.run.h5: $(OUT)/%.plan.h5
	$(SSK) simulate $< --seed 0 -o $@
$(OUT)/%.png: $(OUT)/%.h5
	$(SSK) render $< -o $@ -q

# test drawings (paper Table III) and test walls (Table IV, Figs. 10-13)
$(OUT)/grid.svg $(OUT)/arrowhead.svg $(OUT)/snowflake.svg: | $(OUT)
	$(SSK) pattern $(basename $(notdir $@)) -o $@
$(OUT)/pillar.ply: | $(OUT)            # simulated RGB-D scan of a bumpy column (Figs. 10-11), 172k points (§VIII-B)
	$(SSK) canvas column --width 0.7 --depth 0.35 --height 2.0 --bumps 0.005 --points 172000 --noise 0.002 --seed 1 -o $@
$(OUT)/column.ply: | $(OUT)            # the circular wall of Table IV as a bumpy mesh
	$(SSK) canvas column --bumps 0.01 --seed 1 -o $@
$(OUT)/curved.ply: | $(OUT)            # the curved wall of Table II (a CAD-style mesh)
	$(SSK) canvas curved --width 4.0 -o $@
$(OUT)/t4-column.ply: | $(OUT)
	$(SSK) canvas column --grid 49x2 -o $@
$(OUT)/t4-wave.ply: | $(OUT)
	$(SSK) canvas wave --grid 97x2 -o $@
$(OUT)/t4-curved.ply: | $(OUT)
	$(SSK) canvas curved --grid 376x2 -o $@

# drawing on a wall: %.<wall>.poses.h5 from %.points.h5 and <wall>.uv.h5
$(OUT)/%.column.poses.h5: $(OUT)/%.points.h5 $(OUT)/column.uv.h5
	$(SSK) place $^ -o $@
$(OUT)/%.pillar.poses.h5: $(OUT)/%.points.h5 $(OUT)/pillar.uv.h5
	$(SSK) place $^ -o $@
$(OUT)/%.pillar-projection.poses.h5: $(OUT)/%.points.h5 $(OUT)/pillar.projection.uv.h5
	$(SSK) place $^ -o $@
$(OUT)/%.curved.poses.h5: $(OUT)/%.points.h5 $(OUT)/curved.uv.h5
	$(SSK) place $^ -o $@

# ---- Fig. 11 / Table III ----------------------------------------------------------------
FRACTALS := grid arrowhead snowflake
fractals: $(foreach f,$(FRACTALS),$(OUT)/$(f).pillar.poses.h5 $(OUT)/$(f).pillar-projection.poses.h5 \
            $(OUT)/$(f).pillar.poses.png $(OUT)/$(f).pillar-projection.poses.png) \
          $(OUT)/pillar.uv.h5 $(OUT)/pillar.projection.uv.h5 $(OUT)/pillar.uv.png $(OUT)/pillar.projection.uv.png
	$(PY) report.py table3 $(OUT)

# ---- Table II: 2000x500 mm and 1187x500 mm drawings on the curved wall ---------------------
$(OUT)/wide2000.strokes.h5: $(ASSETS)/drawings/panorama_2000x500.svg | $(OUT)
	$(SSK) strokes $< -o $@
$(OUT)/wide1187.strokes.h5: $(ASSETS)/drawings/panorama_1187x500.svg | $(OUT)
	$(SSK) strokes $< -o $@
$(OUT)/%.greedy.plan.h5: $(OUT)/%.poses.h5
	$(SSK) cover $< --solver greedy --seed 0 -o $@
table2: $(OUT)/wide2000.curved.plan.h5 $(OUT)/wide1187.curved.plan.h5 \
        $(OUT)/wide2000.curved.plan.png $(OUT)/wide1187.curved.plan.png \
        $(OUT)/wide2000.curved.greedy.plan.h5 $(OUT)/wide1187.curved.greedy.plan.h5
	$(PY) report.py table2 $(OUT)

# ---- Table IV: set cover of whole surfaces --------------------------------------------------
$(OUT)/reach.h5: | $(OUT)
	$(SSK) reach --z-range 0.75,1.25 -o $@
$(OUT)/tick.svg: | $(OUT)
	printf '<svg xmlns="http://www.w3.org/2000/svg" width="50mm" height="10mm" viewBox="0 0 50 10"><path d="M0 5 H50" stroke="#000"/></svg>' > $@
$(OUT)/tick.%.poses.h5: $(OUT)/tick.points.h5 $(OUT)/%.uv.h5
	$(SSK) place $^ -o $@
$(OUT)/t4-%.greedy.h5: $(OUT)/tick.t4-%.poses.h5 $(OUT)/reach.h5
	$(SSK) cover $< --reach $(OUT)/reach.h5 --universe surface --solver greedy --no-ik --seed 0 -o $@
$(OUT)/t4-%.ilp.h5: $(OUT)/tick.t4-%.poses.h5 $(OUT)/reach.h5
	$(SSK) cover $< --reach $(OUT)/reach.h5 --universe surface --solver ilp --no-ik --seed 0 -o $@
table4: $(foreach w,column wave curved,$(OUT)/t4-$(w).greedy.h5 $(OUT)/t4-$(w).ilp.h5 \
                                     $(OUT)/t4-$(w).greedy.png $(OUT)/t4-$(w).ilp.png)
	$(PY) report.py table4 $(OUT)

# ---- Fig. 13 and the 5 cm model error (§VIII-D) ---------------------------------------------
hemisphere: | $(OUT)
	$(PY) hemisphere.py $(OUT)

# ---- a tall mural with the lift (3-D coverage) ---------------------------------------------
$(OUT)/mural-wall.ply: | $(OUT)        # a 10 m wave wall, 2.6 m tall
	$(SSK) canvas wave --width 10 --height 2.6 -o $@
$(OUT)/skyline.svg: | $(OUT)
	$(PY) skyline.py 6.4 2.0 $@
$(OUT)/skyline.mural-wall.poses.h5: $(OUT)/skyline.points.h5 $(OUT)/mural-wall.uv.h5
	$(SSK) place $^ --center 0,0.2 -o $@
$(OUT)/mural.plan.h5: $(OUT)/skyline.mural-wall.poses.h5
	$(SSK) cover $< --lift 0,1 --solver ilp --universe drawing --seed 0 -o $@
$(OUT)/mural.plan-3d.png: $(OUT)/mural.plan.h5
	$(SSK) render $< --view 3d -o $@ -q
$(OUT)/mural.part.run.h5: $(OUT)/mural.plan.h5
	$(PY) mural.py $< $@ 2
mural: $(OUT)/mural.plan.png $(OUT)/mural.plan-3d.png $(OUT)/mural.part.run.png

# ---- Unix pipes ---------------------------------------------------------------------------
pipe: $(OUT)/column.uv.h5
	$(SSK) strokes $(DRAWING) --width 0.6 | $(SSK) sample - | $(SSK) place - $(OUT)/column.uv.h5 -o $(OUT)/pipe.poses.h5
	$(SSK) info $(OUT)/pipe.poses.h5

clean:
	rm -rf $(OUT)
