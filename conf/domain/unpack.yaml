# The paper's Unpack problem (domains/unpack): move the green box, blocked by two taller ones.
name: unpack
