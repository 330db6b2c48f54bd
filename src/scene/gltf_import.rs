//! glTF import (to be written).
