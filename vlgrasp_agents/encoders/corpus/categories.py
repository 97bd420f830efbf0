"""The corpus's further everyday categories: none of them is a category of the catalog's seen split.

They were listed as kinds of thing the catalog did not hold; two of them (mango, battery) have since become
unseen objects too, for ThinkGrasp's heavy-clutter files, and their instances here are other mangos and
batteries.

Each row is one kind of thing a person may ask for at a table, with the words a person would use for it
(labels, general labels, functions, shape words), the colours instances come in, an archetype of
:mod:`~vlgrasp_agents.encoders.corpus.archetypes` with a size range per parameter, and a few captions.
A colour slot written ``=body`` copies the colour drawn for slot ``body``. The first colour slot gives the
instance's colour word. Rows use ``|`` to separate several phrases in one field, as the catalog does.

Size: a table, one row per category; splitting it would only scatter the vocabulary.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Category:
    """One further category: its words, its archetype, size ranges and colour options."""

    name: str
    labels: tuple[str, ...]
    general_labels: tuple[str, ...]
    functions: tuple[str, ...]
    shapes: tuple[str, ...]
    archetype: str
    sizes: dict[str, tuple[float, float]]
    colours: dict[str, tuple[str, ...]]
    captions: tuple[str, ...] = ()
    fixed: dict[str, object] = field(default_factory=dict)


CATEGORIES: list[Category] = []


def _w(text: str) -> tuple[str, ...]:
    return tuple(w.strip() for w in text.split("|") if w.strip())


def _c(
    labels: str,
    general: str,
    functions: str,
    shapes: str,
    archetype: str,
    sizes: dict[str, tuple[float, float]],
    captions: str = "",
    fixed: Mapping[str, object] | None = None,
    **colours: str,
) -> None:
    words = _w(labels)
    CATEGORIES.append(
        Category(
            words[0], words, _w(general), _w(functions), _w(shapes), archetype, sizes,
            {slot: _w(options) for slot, options in colours.items()}, _w(captions), dict(fixed or {}),
        )
    )  # fmt: skip


def _r(lo: float, hi: float) -> tuple[float, float]:
    return (lo, hi)


EAT, DRINK, PLAY, HOLD, CUT = "eat", "drink", "play", "hold other things", "cut"
WRITE, FIX, STICK, CLEAN = "write", "fix things", "stick things together", "clean"
HEAD = {"head_kind": "box"}
ROUND_HEAD = {"head_kind": "ellipsoid"}
DISK_HEAD = {"head_kind": "disk"}
CROSS_HEAD = {"head_kind": "cross"}
BRIGHT = "red|blue|yellow|green|orange|pink|purple|white|black"

# fmt: off
# ---- food ------------------------------------------------------------------------------------------------
_c("bagel", "food|bread", EAT, "round", "annulus",
   dict(r_out=_r(.045, .055), thickness=_r(.018, .024), height=_r(.025, .035)),
   "a bagel with a hole in the middle|a ring of baked bread", body="tan|brown|gold", inner="cream|tan")
_c("donut|doughnut", "food|snack", EAT, "round", "annulus",
   dict(r_out=_r(.04, .05), thickness=_r(.02, .026), height=_r(.025, .035)),
   "a sweet fried donut|a donut with icing", body="pink|brown|tan|white", inner="brown|tan")
_c("cookie|biscuit", "food|snack", EAT, "round", "disk", dict(radius=_r(.03, .04), height=_r(.008, .012)),
   "a round cookie|a biscuit to eat", body="tan|brown|gold", top="brown|dark_grey")
_c("chocolate bar|chocolate", "food|snack", EAT, "", "slab",
   dict(x=_r(.12, .16), y=_r(.05, .07), z=_r(.01, .015)), "a wrapped bar of chocolate",
   body="brown|purple|red|dark_red|blue", stripe="gold|white|silver")
_c("cheese wedge|cheese", "food", EAT, "", "wedge",
   dict(length=_r(.08, .11), width=_r(.05, .07), height=_r(.04, .06)), "a wedge of cheese",
   body="yellow|gold|cream", rind="orange|yellow|red")
_c("bread roll|bun", "food|bread", EAT, "round", "blob",
   dict(rx=_r(.05, .06), ry=_r(.035, .045), rz=_r(.03, .04)),
   "a small loaf of bread", body="tan|gold|brown", spot="cream|tan")
_c("egg", "food", EAT, "round", "blob", dict(rx=_r(.028, .032), ry=_r(.021, .024), rz=_r(.021, .024)),
   "an egg from a hen|a raw egg", body="white|cream|tan", spot="white|cream")
_c("sausage", "food|meat", EAT, "long", "stick", dict(length=_r(.12, .16), radius=_r(.012, .016)),
   "a sausage to eat", body="brown|red|dark_red", tip="brown|dark_red")
_c("sandwich", "food", EAT, "", "wedge", dict(length=_r(.1, .12), width=_r(.09, .11), height=_r(.03, .045)),
   "half a sandwich|a sandwich for lunch", body="cream|tan", rind="tan|brown")
_c("cereal box|cereal", "food", EAT, "", "slab", dict(x=_r(.16, .22), y=_r(.12, .16), z=_r(.05, .07)),
   "a box of breakfast cereal", body="red|blue|yellow|green|orange", stripe="white|yellow|red")
_c("soup can|tin can|tin", "food", EAT, "cylindrical", "standing",
   dict(radius=_r(.033, .038), height=_r(.09, .11)),
   "a can of soup", body="red|white|green|orange", top="silver|grey")
_c("tuna can|tin", "food", EAT, "cylindrical", "standing", dict(radius=_r(.04, .045), height=_r(.035, .045)),
   "a flat can of tuna", body="blue|yellow|silver|red", top="silver")
_c("yogurt pot|yogurt", "food", EAT, "", "vessel",
   dict(top_r=_r(.035, .04), bottom_r=_r(.028, .032), height=_r(.06, .08)), "a pot of yogurt",
   body="white|pink|yellow|blue", rim="silver|white")
_c("lollipop|candy", "food|snack", EAT, "round", "handled",
   dict(handle_len=_r(.07, .09), handle_r=_r(.002, .003), head_len=_r(.035, .045), head_w=_r(.035, .045),
        head_h=_r(.01, .015)), "a lollipop on a stick|a sweet", DISK_HEAD,
   head="red|green|pink|orange|purple|yellow", handle="white")
_c("muffin|cupcake", "food|snack", EAT, "round", "blob",
   dict(rx=_r(.033, .038), ry=_r(.033, .038), rz=_r(.03, .035)),
   "a baked muffin", body="brown|tan|gold", spot="dark_grey|brown|purple|pink")
_c("popsicle|ice lolly", "food|snack", EAT, "", "handled",
   dict(handle_len=_r(.04, .05), handle_r=_r(.003, .004), head_len=_r(.06, .075), head_w=_r(.035, .045),
        head_h=_r(.018, .022)), "an ice lolly on a stick", HEAD,
   head="pink|red|orange|purple|yellow|green", handle="tan")
_c("rice cake", "food|snack", EAT, "round", "disk", dict(radius=_r(.04, .048), height=_r(.014, .02)),
   "a puffed rice cake", body="cream|white", top="tan|cream")
_c("butter", "food", EAT, "", "slab", dict(x=_r(.1, .12), y=_r(.03, .036), z=_r(.03, .036)),
   "a block of butter", body="yellow|cream", stripe="white|gold|blue")
# ---- fruit -----------------------------------------------------------------------------------------------
_c("mango", "fruit", EAT, "", "blob", dict(rx=_r(.05, .06), ry=_r(.035, .04), rz=_r(.033, .038)),
   "a ripe mango", body="orange|yellow|green|red", spot="green|brown")
_c("avocado", "fruit", EAT, "", "blob", dict(rx=_r(.045, .055), ry=_r(.032, .037), rz=_r(.03, .035)),
   "an avocado", body="dark_green|green|brown", spot="brown")
_c("coconut", "fruit", EAT, "round", "blob", dict(rx=_r(.05, .06), ry=_r(.048, .056), rz=_r(.045, .055)),
   "a hairy coconut", body="brown|tan", spot="dark_grey|brown")
_c("grapes|bunch of grapes", "fruit", EAT, "round", "cluster",
   dict(radius=_r(.01, .013), count=_r(5, 8), spread=_r(1.2, 1.8)), "a bunch of grapes",
   body="purple|green|lime|dark_red", stem="brown|green")
_c("cherries|cherry", "fruit", EAT, "round", "cluster",
   dict(radius=_r(.011, .013), count=_r(2, 3), spread=_r(1.0, 1.2)), "two cherries on a stem",
   body="red|dark_red", stem="green|brown")
_c("apricot", "fruit", EAT, "round", "blob", dict(rx=_r(.022, .026), ry=_r(.021, .025), rz=_r(.02, .024)),
   "a small apricot", body="orange|peach|yellow", spot="brown|red")
_c("melon", "fruit", EAT, "round", "blob", dict(rx=_r(.07, .08), ry=_r(.06, .068), rz=_r(.055, .062)),
   "a whole melon", body="green|yellow|lime|cream", spot="brown|green")
_c("watermelon slice|watermelon", "fruit", EAT, "", "wedge",
   dict(length=_r(.12, .15), width=_r(.025, .035), height=_r(.05, .07)), "a slice of watermelon",
   body="red|pink", rind="green|dark_green")
_c("pineapple", "fruit", EAT, "", "blob", dict(rx=_r(.045, .052), ry=_r(.045, .052), rz=_r(.07, .085)),
   "a pineapple with a green top", body="brown|gold|tan", spot="green|dark_green")
_c("grapefruit", "fruit", EAT, "round", "blob", dict(rx=_r(.045, .05), ry=_r(.045, .05), rz=_r(.042, .047)),
   "a grapefruit", body="pink|yellow|orange", spot="green|brown")
# ---- vegetables ------------------------------------------------------------------------------------------
_c("potato", "vegetable", EAT, "", "blob", dict(rx=_r(.04, .05), ry=_r(.03, .035), rz=_r(.025, .03)),
   "a raw potato", body="tan|brown|gold", spot="brown")
_c("onion", "vegetable", EAT, "round", "blob", dict(rx=_r(.035, .04), ry=_r(.035, .04), rz=_r(.033, .038)),
   "an onion", body="brown|purple|white|tan|gold", spot="tan|white")
_c("cucumber", "vegetable", EAT, "long", "stick", dict(length=_r(.16, .2), radius=_r(.018, .022)),
   "a long green cucumber", body="green|dark_green", tip="lime|green")
_c("zucchini|courgette", "vegetable", EAT, "long", "stick", dict(length=_r(.16, .2), radius=_r(.02, .025)),
   "a courgette", body="dark_green|green|yellow", tip="green|brown")
_c("corn|corn cob", "vegetable", EAT, "long", "stick", dict(length=_r(.15, .19), radius=_r(.022, .026)),
   "an ear of corn", body="yellow|gold", tip="green|lime")
_c("garlic", "vegetable", EAT, "round", "blob", dict(rx=_r(.025, .03), ry=_r(.025, .03), rz=_r(.02, .025)),
   "a bulb of garlic", body="white|cream|light_grey", spot="tan|purple")
_c("radish", "vegetable", EAT, "round", "blob", dict(rx=_r(.018, .022), ry=_r(.018, .022), rz=_r(.017, .021)),
   "a small radish", body="red|pink|purple|white", spot="green")
_c("cabbage|lettuce", "vegetable", EAT, "round", "blob",
   dict(rx=_r(.06, .07), ry=_r(.06, .07), rz=_r(.05, .06)),
   "a head of cabbage", body="green|lime|purple", spot="white|cream")
_c("broccoli", "vegetable", EAT, "", "cluster",
   dict(radius=_r(.018, .022), count=_r(4, 6), spread=_r(1.0, 1.3)),
   "a head of broccoli", body="green|dark_green", stem="lime|green")
_c("mushroom", "vegetable", EAT, "", "standing", dict(radius=_r(.025, .035), height=_r(.04, .06)),
   "a mushroom with a cap", {"top_frac": 0.45}, body="cream|white|tan", top="brown|tan|red")
# ---- drinks ----------------------------------------------------------------------------------------------
_c("soda bottle|bottle", "drink", DRINK, "cylindrical", "model:bottle",
   dict(height=_r(.2, .25), radius=_r(.03, .04)), "a plastic bottle of soda",
   body="green|light_blue|white|red|orange", cap="red|white|black|blue|green", label="red|white|yellow|blue")
_c("wine bottle|bottle", "drink", DRINK, "cylindrical", "model:bottle",
   dict(height=_r(.25, .3), radius=_r(.035, .04)), "a glass bottle of wine",
   body="dark_green|dark_red|black|navy", cap="gold|dark_red|black", label="white|cream|gold")
_c("milk bottle|milk", "drink", DRINK, "cylindrical", "model:bottle",
   dict(height=_r(.18, .22), radius=_r(.035, .04)), "a bottle of milk",
   body="white|cream", cap="blue|red|green|silver", label="white|blue|red")
_c("beer can|can", "drink", DRINK, "cylindrical", "standing",
   dict(radius=_r(.032, .035), height=_r(.11, .125)),
   "a tall can of beer", {"top_frac": 0.06}, body="gold|silver|green|dark_red|navy", top="silver")
_c("thermos|flask", "drink|container", DRINK, "cylindrical", "standing",
   dict(radius=_r(.035, .04), height=_r(.18, .24)), "a flask that keeps tea hot", {"top_frac": 0.2},
   body="silver|black|red|blue|green", top="black|grey|silver")
_c("coffee cup|cup", "cup|drink", DRINK, "", "vessel",
   dict(top_r=_r(.04, .045), bottom_r=_r(.029, .032), height=_r(.1, .13)), "a takeaway coffee cup",
   body="white|brown|tan|black", rim="black|white|brown")
_c("teacup|cup", "cup|container", DRINK, "", "vessel",
   dict(top_r=_r(.04, .045), bottom_r=_r(.025, .03), height=_r(.05, .06)), "a china teacup",
   body="white|cream|pink|light_blue", rim="gold|blue|pink")
# ---- toiletries ------------------------------------------------------------------------------------------
_c("toothbrush", "toiletry", "brush teeth", "long", "handled",
   dict(handle_len=_r(.12, .14), handle_r=_r(.005, .006), head_len=_r(.025, .03), head_w=_r(.012, .014),
        head_h=_r(.012, .016)), "a toothbrush with bristles", HEAD,
   handle="blue|pink|green|white|purple|red", head="white|light_blue")
_c("comb", "toiletry", "comb hair", "long", "slab", dict(x=_r(.12, .16), y=_r(.025, .035), z=_r(.004, .006)),
   "a comb for hair", body="black|brown|pink|blue|tan", stripe="=body")
_c("hairbrush|brush", "toiletry", "comb hair", "", "handled",
   dict(handle_len=_r(.1, .12), handle_r=_r(.01, .013), head_len=_r(.07, .09), head_w=_r(.05, .06),
        head_h=_r(.02, .025)), "a hairbrush", ROUND_HEAD,
   handle="black|pink|purple|brown|blue", head="black|white|grey")
_c("razor", "toiletry", "shave", "", "handled",
   dict(handle_len=_r(.09, .11), handle_r=_r(.005, .007), head_len=_r(.01, .013), head_w=_r(.035, .045),
        head_h=_r(.01, .014)), "a razor for shaving", HEAD,
   handle="blue|orange|pink|white|black", head="grey|silver|white")
_c("shampoo bottle|shampoo|bottle", "toiletry", "wash hair", "", "model:squeeze_bottle",
   dict(height=_r(.16, .22)), "a bottle of shampoo", body="purple|pink|blue|green|white|orange",
   cap="white|black|silver")
_c("lotion", "toiletry", "", "cylindrical", "standing", dict(radius=_r(.025, .03), height=_r(.14, .17)),
   "a bottle of hand lotion", {"top_frac": 0.2}, body="white|cream|pink|light_blue", top="white|silver|gold")
_c("deodorant", "toiletry", "", "cylindrical", "standing", dict(radius=_r(.02, .024), height=_r(.12, .15)),
   "a can of deodorant", {"top_frac": 0.25}, body="white|blue|black|pink|grey", top="white|black|silver|blue")
_c("lipstick", "toiletry|makeup", "", "long", "stick", dict(length=_r(.07, .08), radius=_r(.009, .011)),
   "a tube of lipstick", {"tip_frac": 0.3}, body="black|gold|silver", tip="red|pink|dark_red|purple")
_c("nail polish", "toiletry|makeup", "paint nails", "", "standing",
   dict(radius=_r(.015, .018), height=_r(.06, .07)), "a bottle of nail polish", {"top_frac": 0.45},
   body="red|pink|purple|dark_red|black", top="black")
_c("perfume", "toiletry", "", "", "slab", dict(x=_r(.05, .06), y=_r(.03, .04), z=_r(.06, .08)),
   "a bottle of perfume", {"corner": 0.005}, body="pink|purple|light_blue|gold|cream",
   stripe="gold|silver|black")
_c("soap|bar of soap", "cleaner|toiletry", CLEAN + "|wash hands", "", "slab",
   dict(x=_r(.08, .1), y=_r(.05, .06), z=_r(.025, .03)), "a bar of soap for washing hands", {"corner": 0.015},
   body="white|pink|light_blue|cream|lime|purple", stripe="=body")
_c("toilet roll|toilet paper", "toiletry", CLEAN, "round", "annulus",
   dict(r_out=_r(.05, .055), thickness=_r(.03, .036), height=_r(.1, .11)), "a roll of toilet paper",
   body="white|cream", inner="tan|brown")
_c("hair clip", "toiletry", "hold hair", "", "slab", dict(x=_r(.06, .08), y=_r(.015, .02), z=_r(.008, .012)),
   "a clip for hair", body="black|brown|pink|purple", stripe="=body")
# ---- cleaning --------------------------------------------------------------------------------------------
_c("dish brush|brush", "cleaner", CLEAN, "long", "handled",
   dict(handle_len=_r(.14, .18), handle_r=_r(.009, .011), head_len=_r(.04, .05), head_w=_r(.05, .06),
        head_h=_r(.035, .045)), "a brush for washing dishes", DISK_HEAD,
   handle="white|green|blue|tan|red", head="white|tan|yellow")
_c("duster|feather duster", "cleaner", CLEAN, "long", "handled",
   dict(handle_len=_r(.15, .2), handle_r=_r(.007, .009), head_len=_r(.1, .13), head_w=_r(.045, .055),
        head_h=_r(.035, .045)), "a duster for dusting shelves", ROUND_HEAD,
   head="pink|purple|yellow|grey|white", handle="black|tan|white")
_c("cleaning cloth|cloth|rag", "cleaner", CLEAN, "", "slab",
   dict(x=_r(.12, .15), y=_r(.1, .13), z=_r(.008, .012)), "a cloth for wiping the table",
   body="blue|yellow|pink|green|white|orange", stripe="white|grey")
_c("detergent|detergent bottle|bottle", "cleaner", CLEAN, "", "model:bleach_bottle", {},
   "a bottle of laundry detergent", body="orange|blue|purple|green|red", cap="white|black|orange|blue")
_c("dustpan", "cleaner", CLEAN, "", "handled",
   dict(handle_len=_r(.08, .1), handle_r=_r(.011, .013), head_len=_r(.16, .2), head_w=_r(.17, .21),
        head_h=_r(.015, .025)), "a dustpan for sweeping up", HEAD,
   head="grey|red|blue|green|black", handle="=head")
_c("scouring pad|scourer", "cleaner", CLEAN, "", "slab", dict(x=_r(.08, .1), y=_r(.06, .07), z=_r(.01, .015)),
   "a scouring pad for scrubbing pans", body="green|dark_green|grey|silver", stripe="=body")
_c("squeegee", "cleaner", CLEAN, "", "handled",
   dict(handle_len=_r(.12, .15), handle_r=_r(.009, .011), head_len=_r(.015, .02), head_w=_r(.18, .22),
        head_h=_r(.025, .035)), "a squeegee for cleaning windows", HEAD,
   handle="black|blue|grey|yellow", head="black|grey")
_c("lint roller", "cleaner", CLEAN, "", "handled",
   dict(handle_len=_r(.08, .1), handle_r=_r(.011, .013), head_len=_r(.045, .055), head_w=_r(.09, .11),
        head_h=_r(.045, .055)), "a sticky roller for lint", CROSS_HEAD,
   handle="grey|blue|black", head="white|cream")
_c("toilet brush|brush", "cleaner", CLEAN, "long", "handled",
   dict(handle_len=_r(.2, .25), handle_r=_r(.008, .01), head_len=_r(.07, .08), head_w=_r(.06, .07),
        head_h=_r(.06, .07)), "a brush for the toilet", ROUND_HEAD,
   head="white|grey|black|blue", handle="white|grey|black")
_c("wet wipes|wipes", "cleaner", CLEAN, "", "slab", dict(x=_r(.17, .2), y=_r(.1, .11), z=_r(.035, .05)),
   "a pack of wet wipes", {"corner": 0.015}, body="white|light_blue|green|pink", stripe="blue|green|yellow")
_c("dish soap|washing-up liquid", "cleaner", CLEAN, "cylindrical", "standing",
   dict(radius=_r(.028, .033), height=_r(.17, .2)), "a bottle of washing-up liquid", {"top_frac": 0.15},
   body="green|yellow|blue|orange|purple", top="white|black|green")
# ---- stationery ------------------------------------------------------------------------------------------
_c("crayon", "stationery", WRITE + "|draw", "long", "stick", dict(length=_r(.08, .1), radius=_r(.005, .006)),
   "a wax crayon for drawing", body="red|blue|green|yellow|orange|purple|pink|brown|black", tip="=body")
_c("highlighter", "stationery", WRITE, "long", "stick", dict(length=_r(.11, .13), radius=_r(.008, .01)),
   "a highlighter pen", {"tip_frac": 0.3}, body="yellow|pink|green|orange|blue", tip="=body")
_c("chalk|stick of chalk", "stationery", WRITE + "|draw", "long", "stick",
   dict(length=_r(.07, .09), radius=_r(.005, .006)), "a stick of chalk", body="white|yellow|pink|light_blue",
   tip="=body")
_c("fountain pen|pen", "stationery", WRITE, "long", "stick", dict(length=_r(.13, .15), radius=_r(.006, .007)),
   "a fountain pen with a metal nib", {"tip_frac": 0.1}, body="black|navy|dark_red|dark_green",
   tip="gold|silver")
_c("ruler", "stationery", "measure", "long", "slab", dict(x=_r(.15, .3), y=_r(.025, .035), z=_r(.003, .005)),
   "a ruler with a scale", body="white|yellow|light_blue|silver|tan", stripe="black|dark_grey")
_c("notebook", "stationery", WRITE, "", "slab", dict(x=_r(.15, .21), y=_r(.1, .15), z=_r(.01, .02)),
   "a notebook for notes", body="red|blue|black|green|yellow|purple|orange", stripe="white|black|silver")
_c("book", "reading material", "read", "", "slab", dict(x=_r(.15, .23), y=_r(.11, .16), z=_r(.02, .04)),
   "a book to read|a paperback book", body="red|blue|black|green|yellow|white|brown",
   stripe="white|gold|cream")
_c("sticky notes|post-it notes", "stationery", WRITE, "cubic", "slab",
   dict(x=_r(.072, .078), y=_r(.072, .078), z=_r(.015, .025)), "a pad of sticky notes",
   body="yellow|pink|lime|orange|light_blue", stripe="=body")
_c("pencil sharpener|sharpener", "stationery", "sharpen pencils", "cubic", "slab",
   dict(x=_r(.03, .035), y=_r(.02, .025), z=_r(.02, .025)), "a small pencil sharpener",
   body="red|blue|silver|green|yellow", stripe="silver")
_c("envelope", "stationery", "send a letter", "", "slab",
   dict(x=_r(.2, .23), y=_r(.1, .12), z=_r(.003, .004)),
   "a paper envelope", body="white|cream|tan|light_blue", stripe="red|blue|white")
_c("paintbrush|brush", "stationery|tool", "paint", "long", "handled",
   dict(handle_len=_r(.14, .17), handle_r=_r(.004, .006), head_len=_r(.025, .035), head_w=_r(.01, .014),
        head_h=_r(.009, .012)), "a paintbrush", ROUND_HEAD, handle="red|tan|black|blue|yellow",
   head="tan|black|white|brown")
_c("paint tube|paint", "stationery", "paint", "long", "model:tube_pack", {}, "a tube of paint",
   body="white|silver|red|blue|yellow|green", cap="black|white|red")
_c("hole punch", "stationery", "", "", "slab", dict(x=_r(.1, .12), y=_r(.06, .07), z=_r(.05, .06)),
   "a hole punch for paper", {"corner": 0.008}, body="black|grey|silver|blue", stripe="silver")
_c("clipboard", "stationery", WRITE, "", "slab", dict(x=_r(.2, .23), y=_r(.15, .18), z=_r(.004, .006)),
   "a clipboard with a metal clip", body="brown|tan|blue|black", stripe="silver")
_c("tape dispenser", "stationery", STICK, "", "slab", dict(x=_r(.1, .12), y=_r(.04, .05), z=_r(.05, .06)),
   "a tape dispenser", {"corner": 0.01}, body="black|grey|red|blue|white", stripe="grey|silver")
# ---- tools -----------------------------------------------------------------------------------------------
_c("mallet|rubber mallet", "tool", FIX, "long", "handled",
   dict(handle_len=_r(.15, .2), handle_r=_r(.01, .012), head_len=_r(.05, .065), head_w=_r(.08, .1),
        head_h=_r(.05, .06)), "a mallet with a rubber head", CROSS_HEAD,
   handle="tan|brown|black|yellow", head="black|white|tan|grey")
_c("chisel", "tool", FIX, "long", "handled",
   dict(handle_len=_r(.09, .11), handle_r=_r(.012, .014), head_len=_r(.06, .08), head_w=_r(.015, .02),
        head_h=_r(.005, .007)), "a wood chisel", HEAD, handle="yellow|red|tan|blue", head="silver|grey")
_c("metal file|file", "tool", FIX, "long", "handled",
   dict(handle_len=_r(.08, .1), handle_r=_r(.009, .011), head_len=_r(.12, .15), head_w=_r(.016, .02),
        head_h=_r(.004, .005)), "a metal file for smoothing edges", HEAD, handle="red|black|blue|tan",
   head="grey|dark_grey")
_c("spirit level|level", "tool", "measure", "long", "slab",
   dict(x=_r(.2, .25), y=_r(.035, .045), z=_r(.022, .028)),
   "a spirit level with a bubble", body="yellow|red|blue|green|silver", stripe="lime|green")
_c("paint roller|roller", "tool", "paint", "", "handled",
   dict(handle_len=_r(.12, .15), handle_r=_r(.009, .011), head_len=_r(.045, .055), head_w=_r(.1, .12),
        head_h=_r(.04, .05)), "a paint roller", CROSS_HEAD, handle="red|yellow|black|blue",
   head="white|cream|grey")
_c("saw|hand saw", "tool", CUT, "long", "handled",
   dict(handle_len=_r(.09, .11), handle_r=_r(.014, .016), head_len=_r(.2, .25), head_w=_r(.08, .1),
        head_h=_r(.003, .004)), "a hand saw for cutting wood", HEAD,
   handle="red|yellow|black|orange|brown", head="silver|grey")
_c("utility knife|box cutter", "tool", CUT, "long", "slab",
   dict(x=_r(.13, .16), y=_r(.02, .025), z=_r(.015, .02)),
   "a utility knife with a sliding blade", {"corner": 0.006}, body="yellow|orange|black|blue",
   stripe="silver|black")
_c("bolt|screw", "tool", FIX, "long", "handled",
   dict(handle_len=_r(.05, .07), handle_r=_r(.004, .006), head_len=_r(.006, .008), head_w=_r(.018, .024),
        head_h=_r(.006, .008)), "a metal bolt", DISK_HEAD, handle="silver|grey|gold", head="=handle")
_c("nut|hex nut", "tool", FIX, "round", "annulus",
   dict(r_out=_r(.012, .018), thickness=_r(.006, .008), height=_r(.008, .012)), "a metal nut for a bolt",
   body="silver|grey|gold", inner="grey|dark_grey")
_c("trowel|garden trowel", "tool", "dig", "", "handled",
   dict(handle_len=_r(.1, .12), handle_r=_r(.012, .014), head_len=_r(.12, .14), head_w=_r(.06, .08),
        head_h=_r(.004, .006)), "a garden trowel for digging", ROUND_HEAD,
   handle="green|red|tan|black|orange", head="silver|grey")
_c("multimeter", "tool|device", "measure", "", "slab", dict(x=_r(.14, .16), y=_r(.07, .08), z=_r(.035, .045)),
   "a multimeter for testing circuits", {"corner": 0.01}, body="yellow|orange|red|black|grey",
   stripe="black|grey")
_c("flashlight|torch", "tool|device", "light a room|see in the dark", "long", "stick",
   dict(length=_r(.14, .2), radius=_r(.015, .02)), "a flashlight", body="black|red|yellow|silver|blue",
   tip="silver|grey|black")
_c("battery", "device", "", "cylindrical", "stick", dict(length=_r(.045, .055), radius=_r(.006, .008)),
   "a battery", {"tip_frac": 0.25}, body="black|gold|blue|green|silver", tip="gold|silver")
_c("dumbbell|weight", "sports equipment", "exercise", "", "handled",
   dict(handle_len=_r(.07, .09), handle_r=_r(.011, .013), head_len=_r(.025, .035), head_w=_r(.07, .09),
        head_h=_r(.055, .065)), "a small dumbbell", CROSS_HEAD,
   handle="black|grey|blue|pink|purple|red", head="=handle")
# ---- kitchen ---------------------------------------------------------------------------------------------
_c("wooden spoon|spoon", "utensil", "stir|cook", "long", "handled",
   dict(handle_len=_r(.18, .22), handle_r=_r(.006, .008), head_len=_r(.055, .065), head_w=_r(.035, .045),
        head_h=_r(.01, .014)), "a wooden spoon for stirring", ROUND_HEAD, handle="tan|brown", head="=handle")
_c("ladle", "utensil", "serve soup|cook", "long", "handled",
   dict(handle_len=_r(.18, .22), handle_r=_r(.004, .006), head_len=_r(.07, .08), head_w=_r(.07, .08),
        head_h=_r(.025, .035)), "a ladle for soup", DISK_HEAD, handle="silver|black|red|white",
        head="=handle")
_c("whisk", "utensil", "cook", "long", "handled",
   dict(handle_len=_r(.1, .12), handle_r=_r(.01, .012), head_len=_r(.12, .14), head_w=_r(.05, .06),
        head_h=_r(.05, .06)), "a whisk for beating eggs", ROUND_HEAD, handle="black|white|red|silver",
   head="silver|grey")
_c("rolling pin", "utensil", "cook", "long|cylindrical", "stick",
   dict(length=_r(.22, .28), radius=_r(.025, .03)),
   "a rolling pin for dough", {"tip_frac": 0.15}, body="tan|brown|cream|white", tip="tan|brown")
_c("chopsticks|chopstick", "utensil", EAT, "long", "stick", dict(length=_r(.22, .24), radius=_r(.004, .005)),
   "chopsticks for eating", body="tan|black|brown|red|gold", tip="=body")
_c("cutting board|chopping board", "utensil", "cook|" + CUT, "", "slab",
   dict(x=_r(.22, .28), y=_r(.15, .2), z=_r(.012, .02)), "a board for chopping vegetables", {"corner": 0.02},
   body="tan|brown|white|green|light_blue", stripe="=body")
_c("salt shaker|salt", "utensil|container", "season food", "cylindrical", "standing",
   dict(radius=_r(.018, .022), height=_r(.07, .09)), "a salt shaker", {"top_frac": 0.2},
   body="white|cream|light_blue|red", top="silver|grey")
_c("pepper grinder|pepper mill", "utensil", "season food", "cylindrical", "standing",
   dict(radius=_r(.022, .028), height=_r(.14, .18)), "a pepper grinder",
   body="black|brown|tan|silver|dark_red",
   top="silver|black|tan")
_c("measuring jug|jug", "container|utensil", "measure|" + HOLD, "", "vessel",
   dict(top_r=_r(.045, .055), bottom_r=_r(.04, .045), height=_r(.1, .13)), "a measuring jug",
   body="white|light_blue|cream|silver", rim="red|blue|black")
_c("oven mitt|oven glove", "utensil", "cook", "", "blob",
   dict(rx=_r(.085, .1), ry=_r(.055, .065), rz=_r(.018, .024)),
   "a padded oven glove", body="red|blue|grey|green|orange", spot="white|black")
_c("bottle opener|opener", "utensil", "open bottles", "long", "handled",
   dict(handle_len=_r(.07, .09), handle_r=_r(.005, .007), head_len=_r(.028, .034), head_w=_r(.028, .034),
        head_h=_r(.004, .005)), "a bottle opener", DISK_HEAD, handle="black|red|silver|brown",
        head="silver|grey")
_c("spice jar|spices", "container|food", "season food", "cylindrical", "standing",
   dict(radius=_r(.02, .024), height=_r(.08, .1)), "a jar of spices", {"top_frac": 0.2},
   body="dark_red|brown|orange|green|yellow|cream", top="black|white|red|silver")
_c("plate|dinner plate", "utensil|container", "serve food", "round", "disk",
   dict(radius=_r(.09, .12), height=_r(.012, .018)), "a dinner plate",
   body="white|cream|light_blue|blue|red|green|yellow", top="white|cream|blue")
# ---- containers ------------------------------------------------------------------------------------------
_c("bucket|pail", "container", "carry water|" + HOLD, "", "vessel",
   dict(top_r=_r(.08, .1), bottom_r=_r(.06, .075), height=_r(.1, .14)), "a plastic bucket",
   body="red|blue|yellow|green|orange|grey", rim="=body")
_c("flower pot|plant pot", "container", "grow plants", "", "vessel",
   dict(top_r=_r(.055, .07), bottom_r=_r(.04, .05), height=_r(.08, .11)), "a pot for a plant",
   body="brown|tan|orange|white|dark_grey|green", rim="brown|tan|=body")
_c("basket", "container", HOLD, "", "vessel",
   dict(top_r=_r(.08, .1), bottom_r=_r(.07, .08), height=_r(.06, .08)),
   "a woven basket", body="tan|brown|gold|white|red", rim="brown|tan")
_c("tin box|tin", "container", HOLD, "", "slab", dict(x=_r(.12, .15), y=_r(.08, .1), z=_r(.04, .05)),
   "a metal tin with a lid", {"corner": 0.01}, body="red|blue|gold|silver|green", stripe="gold|white|silver")
_c("vase|flower vase", "container", "hold flowers", "", "vessel",
   dict(top_r=_r(.025, .035), bottom_r=_r(.045, .055), height=_r(.15, .2)), "a vase for flowers",
   body="white|light_blue|blue|green|red|cream", rim="gold|white|blue")
_c("jewelry box", "container", HOLD, "", "slab", dict(x=_r(.09, .12), y=_r(.07, .09), z=_r(.05, .07)),
   "a box for rings and necklaces", {"corner": 0.006}, body="pink|purple|dark_red|black|white|brown",
   stripe="gold|silver")
_c("storage box|tub", "container", HOLD, "", "slab", dict(x=_r(.15, .2), y=_r(.12, .14), z=_r(.08, .1)),
   "a plastic storage box", {"corner": 0.015}, body="light_grey|white|light_blue|lime|pink",
   stripe="blue|green|red")
_c("piggy bank|money box", "container|toy", "save money", "", "blob",
   dict(rx=_r(.065, .075), ry=_r(.042, .048), rz=_r(.045, .055)), "a piggy bank for coins",
   body="pink|gold|white|light_blue", spot="black|pink")
_c("glasses case", "container", "hold glasses", "", "blob",
   dict(rx=_r(.075, .085), ry=_r(.028, .033), rz=_r(.018, .022)),
   "a case for glasses", body="black|brown|blue|red|purple", spot="silver|gold")
# ---- toys and games --------------------------------------------------------------------------------------
_c("traffic cone|toy cone", "toy", PLAY, "", "cone", dict(radius=_r(.03, .04), height=_r(.08, .11)),
   "a toy traffic cone", body="orange|red|yellow|lime", base="black|orange|white")
_c("frisbee|flying disc", "toy", PLAY, "round", "disk", dict(radius=_r(.1, .12), height=_r(.012, .02)),
   "a frisbee to throw", body="red|blue|yellow|green|orange|pink|white", top="white|black|yellow")
_c("hockey puck|puck", "toy|sports equipment", PLAY, "round", "disk",
   dict(radius=_r(.035, .04), height=_r(.022, .026)), "an ice hockey puck", body="black|dark_grey",
   top="black|white|red")
_c("marble", "toy", PLAY, "round", "blob", dict(rx=_r(.011, .013), ry=_r(.011, .013), rz=_r(.011, .013)),
   "a glass marble", body="blue|green|red|light_blue|yellow|purple|teal", spot="white|cream")
_c("toy brick|building brick|lego brick", "toy", PLAY, "cubic", "slab",
   dict(x=_r(.03, .065), y=_r(.03, .034), z=_r(.018, .022)), "a plastic building brick",
   body="red|blue|yellow|green|white|black|orange", stripe="=body")
_c("domino", "toy", PLAY, "", "slab", dict(x=_r(.045, .05), y=_r(.022, .025), z=_r(.008, .01)),
   "a domino tile with dots", body="white|black|cream", stripe="black|white")
_c("toy ring|ring toss", "toy", PLAY, "round", "annulus",
   dict(r_out=_r(.06, .075), thickness=_r(.01, .014), height=_r(.012, .016)), "a ring for ring toss",
   body="red|blue|yellow|green|orange|pink", inner="=body")
_c("chess piece|pawn", "toy", PLAY, "", "standing", dict(radius=_r(.014, .018), height=_r(.05, .09)),
   "a chess piece", {"top_frac": 0.3}, body="black|white|cream|brown", top="=body")
_c("stress ball|ball", "toy|ball", PLAY, "round", "blob",
   dict(rx=_r(.03, .035), ry=_r(.03, .035), rz=_r(.029, .034)),
   "a squishy stress ball", body="yellow|red|blue|green|orange|pink|purple", spot="black|white")
_c("baby rattle|rattle", "toy", PLAY, "", "handled",
   dict(handle_len=_r(.06, .08), handle_r=_r(.007, .009), head_len=_r(.045, .055), head_w=_r(.045, .055),
        head_h=_r(.045, .055)), "a baby rattle", ROUND_HEAD, handle="pink|light_blue|yellow|white",
   head="pink|light_blue|yellow|lime|white")
_c("toy drum|drum", "toy", PLAY, "cylindrical", "standing", dict(radius=_r(.05, .06), height=_r(.05, .06)),
   "a little toy drum", {"top_frac": 0.1}, body="red|blue|yellow|green", top="white|cream")
_c("whistle", "toy", PLAY, "", "stick", dict(length=_r(.05, .06), radius=_r(.008, .01)), "a whistle",
   body="red|yellow|blue|silver|green", tip="=body|black")
_c("shuttlecock", "toy|sports equipment", PLAY, "", "cone",
   dict(radius=_r(.028, .033), height=_r(.065, .075)),
   "a badminton shuttlecock", body="white|yellow", base="white|cream")
_c("ping pong paddle|paddle", "toy|sports equipment", PLAY, "", "handled",
   dict(handle_len=_r(.09, .1), handle_r=_r(.011, .013), head_len=_r(.14, .16), head_w=_r(.14, .16),
        head_h=_r(.008, .012)), "a table tennis bat", DISK_HEAD, handle="tan|brown|black", head="red|black")
_c("playing cards|deck of cards|cards", "toy", PLAY, "", "slab",
   dict(x=_r(.088, .092), y=_r(.062, .065), z=_r(.015, .02)), "a deck of playing cards",
   body="red|blue|black|white", stripe="white|gold")
# ---- devices ---------------------------------------------------------------------------------------------
_c("calculator", "device", "do sums", "", "slab", dict(x=_r(.13, .16), y=_r(.07, .085), z=_r(.012, .02)),
   "a pocket calculator", {"corner": 0.006}, body="black|grey|dark_grey|white|blue|silver",
   stripe="grey|light_grey")
_c("game controller|gamepad", "device", PLAY, "", "slab",
   dict(x=_r(.14, .16), y=_r(.09, .1), z=_r(.028, .034)),
   "a game controller", {"corner": 0.03}, body="black|white|grey|red|blue", stripe="black|grey")
_c("usb stick|flash drive", "device", "store files", "long", "slab",
   dict(x=_r(.05, .06), y=_r(.018, .02), z=_r(.008, .009)), "a usb memory stick", {"corner": 0.003},
   body="black|blue|red|silver|white", stripe="silver")
_c("power bank|battery pack", "device", "charge a phone", "", "slab",
   dict(x=_r(.09, .11), y=_r(.06, .07), z=_r(.015, .022)), "a power bank", {"corner": 0.008},
   body="black|white|silver|blue|pink", stripe="black|grey")
_c("watch|wristwatch", "device", "tell the time", "round", "disk",
   dict(radius=_r(.02, .025), height=_r(.009, .012)),
   "a wristwatch", body="black|silver|gold|brown", top="white|black|navy")
_c("camera", "device", "take photos", "", "slab", dict(x=_r(.11, .13), y=_r(.06, .08), z=_r(.06, .08)),
   "a digital camera", {"corner": 0.008}, body="black|silver|grey|red", stripe="black|dark_grey")
_c("speaker|smart speaker", "device", "play music", "cylindrical", "standing",
   dict(radius=_r(.04, .05), height=_r(.08, .1)), "a small speaker", {"top_frac": 0.1},
   body="black|grey|white|light_grey|navy", top="black|grey")
_c("light bulb|bulb", "device", "light a room", "round", "blob",
   dict(rx=_r(.028, .032), ry=_r(.028, .032), rz=_r(.038, .045)), "a light bulb", body="white|cream|yellow",
   spot="silver|grey")
_c("charger|phone charger", "device", "charge a phone", "cubic", "slab",
   dict(x=_r(.04, .05), y=_r(.04, .05), z=_r(.025, .03)), "a phone charger", {"corner": 0.004},
   body="white|black|grey", stripe="grey|white")
_c("keyboard", "device", "type", "", "slab", dict(x=_r(.24, .3), y=_r(.09, .12), z=_r(.018, .024)),
   "a computer keyboard", body="black|white|grey|silver", stripe="dark_grey|light_grey")
_c("thermometer", "device|medicine", "measure", "long", "stick",
   dict(length=_r(.12, .14), radius=_r(.005, .006)),
   "a thermometer", {"tip_frac": 0.15}, body="white|blue|light_blue|green", tip="silver|grey")
# ---- household -------------------------------------------------------------------------------------------
_c("candle", "household item", "light a room", "cylindrical", "standing",
   dict(radius=_r(.02, .035), height=_r(.06, .12)), "a wax candle", {"top_frac": 0.05},
   body="white|cream|red|purple|pink|blue|yellow", top="=body")
_c("padlock|lock", "household item", "lock things", "", "slab",
   dict(x=_r(.04, .05), y=_r(.02, .025), z=_r(.045, .055)),
   "a padlock", {"corner": 0.006}, body="gold|silver|red|blue|black", stripe="silver|grey")
_c("wallet|purse", "household item", "carry money", "", "slab",
   dict(x=_r(.1, .12), y=_r(.08, .09), z=_r(.015, .02)),
   "a leather wallet", {"corner": 0.006}, body="black|brown|tan|dark_red|navy", stripe="=body|black")
_c("key|house key", "household item", "unlock a door", "", "handled",
   dict(handle_len=_r(.04, .05), handle_r=_r(.0025, .0035), head_len=_r(.025, .03), head_w=_r(.025, .03),
        head_h=_r(.003, .004)), "a door key", DISK_HEAD, handle="silver|gold|grey",
   head="silver|gold|grey|black|red|blue")
_c("coaster", "household item", "", "round", "disk", dict(radius=_r(.045, .05), height=_r(.004, .006)),
   "a coaster for a glass", body="tan|brown|white|black|blue|green", top="white|black|red|tan")
_c("clothes peg|peg", "household item", "hang washing", "long", "slab",
   dict(x=_r(.07, .075), y=_r(.01, .012), z=_r(.01, .012)), "a clothes peg",
   body="red|blue|yellow|green|tan|white|pink", stripe="silver")
_c("matchbox|matches", "household item", "light a fire", "", "slab",
   dict(x=_r(.05, .055), y=_r(.035, .04), z=_r(.014, .016)), "a box of matches",
   body="red|yellow|blue|white|brown", stripe="brown|black")
_c("lighter", "household item", "light a fire", "", "slab",
   dict(x=_r(.06, .08), y=_r(.022, .025), z=_r(.012, .015)),
   "a lighter", {"corner": 0.006}, body="red|blue|yellow|green|black|orange|pink", stripe="silver")
_c("bandage box|plasters", "medicine", "heal a cut", "", "slab",
   dict(x=_r(.085, .095), y=_r(.055, .065), z=_r(.028, .034)),
   "a box of sticking plasters", body="white|tan|blue", stripe="red|blue")
_c("pill bottle|medicine", "medicine", "", "cylindrical", "standing",
   dict(radius=_r(.02, .025), height=_r(.06, .08)),
   "a bottle of pills", {"top_frac": 0.25}, body="orange|white|brown", top="white")
# fmt: on


def category_names() -> list[str]:
    """The further categories' names (each category's first label)."""
    return [c.name for c in CATEGORIES]
