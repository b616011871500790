#pragma once
// compare.html of `tmls compare` (see sections_figures.hpp).
#include "tmls/report/sections_figures.hpp"
