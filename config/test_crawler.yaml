# The tiny test config on the FE crawler:
#   snakemake --workflow-profile workflow/profiles/default --configfile config/test.yaml config/test_crawler.yaml
# A coarse crawler (250 um elements along x, two through each layer) on short six-parameter cycles: this checks that the
# crawler runs through every step of the workflow (records, areas, fits, optimum, verification, the fine
# check on a mesh twice as fine, plots), not the optimum. The crawler section is generated from fea.plants.crawler.CrawlerSettings
# (`python -m analysis schema` lists every key).
plant: crawler
crawler:
  element_length_m: 2.5e-4
  elements_per_layer: 2
waveform:
  parameterisation: six
  full_ranges:
    t_cool: [1.0, 1.5]
    t_heat: [0.5, 1.0]
fine_check:
  levels:
    - element_length_m: 1.25e-4
