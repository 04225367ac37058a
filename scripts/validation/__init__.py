"""What the validation scripts share: Radiance's tools and skies (``radiance``), the office's
Radiance scene and rtrace readings (``office``), Radiance's annual methods (``annual``) and the
hand-written Radiance rooms (``rooms``). The tests use them too; they import nothing of the
tests."""
