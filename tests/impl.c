/* The one translation unit that holds the implementation; the test files include only the
   declarations, so the header is also tested across translation units. */
#define ADAPTIVE_SHEET_IMPLEMENTATION
#include "adaptive_sheet.h"
