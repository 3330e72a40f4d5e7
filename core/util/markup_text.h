#pragma once

// Text for XML and HTML (OpenSim MarkerSet files, mc-report's page): the
// characters that would end or open markup, as entities.

#include <string>
#include <string_view>

namespace mc {

// & < > " as &amp; &lt; &gt; &quot; (safe in text and in "-quoted attributes).
std::string MarkupEscape(std::string_view text);

}  // namespace mc
