#include "common.h"

int main(int argc, char** argv) { return omnitune::app::Main(argc, argv); }
