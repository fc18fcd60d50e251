int esam_baseline_placeholder = 0;
